"""Rasterisation of shapes domains against independent references.

References are computed here from the raw obstacle parameters, never from the code under test:
cell counts from exact rational arithmetic, rectangles by direct comparison, circles and
polygons with exact ``Fraction`` arithmetic (so boundary cases are decided exactly).
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from swarmtopo.domain import domain_grid, load_domain, parse_shapes, rasterize
from swarmtopo.errors import DomainError
from swarmtopo.grid import Grid, n_cells

# --------------------------------------------------------------------------- references


def expected_cells(length: float, h: float) -> int:
    """ceil(length / h) in exact arithmetic, a ratio within 1e-9 of an integer counting as it."""
    ratio = Fraction(length) / Fraction(h)
    nearest = round(ratio)
    if abs(ratio - nearest) <= Fraction(1, 10**9) * max(1, ratio):
        return int(nearest)
    return math.ceil(ratio)


def centres(n: int, h: float) -> np.ndarray:
    """Cell centres ``h * (i + 1/2)`` of a grid whose lower-left corner is 0."""
    return np.array([h * (i + 0.5) for i in range(n)])


def rect_reference(xc, yc, rect):
    xmin, ymin, xmax, ymax = rect
    return (xc >= xmin) & (xc <= xmax) & (yc >= ymin) & (yc <= ymax)


def circle_reference(xc, yc, center, radius):
    """Exact closed-disc test; also returns the cells too close to the circle to call in floats."""
    cx, cy, r2 = Fraction(center[0]), Fraction(center[1]), Fraction(radius) ** 2
    inside = np.zeros(xc.shape, dtype=bool)
    near = np.zeros(xc.shape, dtype=bool)
    # Only cells in the circle's bounding box can be inside.
    box = (np.abs(xc - center[0]) <= radius + 1e-9) & (np.abs(yc - center[1]) <= radius + 1e-9)
    for idx in zip(*np.nonzero(box)):
        d2 = (Fraction(xc[idx]) - cx) ** 2 + (Fraction(yc[idx]) - cy) ** 2
        inside[idx] = d2 <= r2
        near[idx] = abs(d2 - r2) <= Fraction(1, 10**12) * max(r2, 1)
    return inside, near


def _on_segment(px, py, ax, ay, bx, by) -> bool:
    cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    return cross == 0 and min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)


def on_polygon_boundary(x: float, y: float, vertices) -> bool:
    px, py = Fraction(x), Fraction(y)
    vs = [(Fraction(a), Fraction(b)) for a, b in vertices]
    return any(_on_segment(px, py, ax, ay, bx, by) for (ax, ay), (bx, by) in zip(vs, vs[1:] + vs[:1]))


def point_in_closed_polygon(x: float, y: float, vertices) -> bool:
    """Exact (rational) even-odd test with the boundary counted as inside."""
    if on_polygon_boundary(x, y, vertices):
        return True
    px, py = Fraction(x), Fraction(y)
    vs = [(Fraction(a), Fraction(b)) for a, b in vertices]
    inside = False
    for (ax, ay), (bx, by) in zip(vs, vs[1:] + vs[:1]):
        if (ay > py) != (by > py):
            x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
            if px < x_cross:
                inside = not inside
    return inside


def polygon_reference(xc, yc, vertices):
    """Closed polygon test: a float even-odd test, redone exactly for cells near the boundary.

    Returns the inside mask and the cells within 1e-9 of the boundary but not on it, where
    floating-point geometry may legitimately decide either way. Centres exactly on the boundary
    are decided (inside: obstacles are closed).
    """
    vs = np.asarray(vertices, dtype=np.float64)
    inside = np.zeros(xc.shape, dtype=bool)
    dist = np.full(xc.shape, np.inf)
    for (ax, ay), (bx, by) in zip(vs, np.roll(vs, -1, axis=0)):
        crosses = (ay > yc) != (by > yc)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = ax + (yc - ay) * (bx - ax) / (by - ay)
        inside ^= crosses & (xc < x_cross)
        # distance from each centre to the segment
        dx, dy = bx - ax, by - ay
        s = np.clip(((xc - ax) * dx + (yc - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
        dist = np.minimum(dist, np.hypot(xc - (ax + s * dx), yc - (ay + s * dy)))
    near = np.zeros(xc.shape, dtype=bool)
    for idx in zip(*np.nonzero(dist < 1e-9)):
        inside[idx] = point_in_closed_polygon(xc[idx], yc[idx], vertices)
        near[idx] = not on_polygon_boundary(xc[idx], yc[idx], vertices)
    return inside, near


def distance_to_polygon(xc, yc, vertices):
    """Euclidean distance from each point to the closed polygon (0 inside), in floats."""
    vs = np.asarray(vertices, dtype=np.float64)
    inside = np.zeros(xc.shape, dtype=bool)
    dist = np.full(xc.shape, np.inf)
    for (ax, ay), (bx, by) in zip(vs, np.roll(vs, -1, axis=0)):
        with np.errstate(divide="ignore", invalid="ignore"):
            inside ^= ((ay > yc) != (by > yc)) & (xc < ax + (yc - ay) * (bx - ax) / (by - ay))
        dx, dy = bx - ax, by - ay
        s = np.clip(((xc - ax) * dx + (yc - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
        dist = np.minimum(dist, np.hypot(xc - (ax + s * dx), yc - (ay + s * dy)))
    return np.where(inside, 0.0, dist)


def reference_occupancy(width, height, h, obstacles):
    """Occupied cells of a shapes domain given as raw YAML-like data; plus 'undecidable' cells."""
    nx, ny = expected_cells(width, h), expected_cells(height, h)
    xc, yc = np.meshgrid(centres(nx, h), centres(ny, h))
    occupied = ~((xc >= 0) & (xc <= width) & (yc >= 0) & (yc <= height))
    near = np.zeros_like(occupied)
    for item in obstacles:
        (kind, value), = item.items()
        if kind == "rectangle":
            occupied |= rect_reference(xc, yc, value)
        elif kind == "circle":
            inside, close = circle_reference(xc, yc, value["center"], value["radius"])
            occupied |= inside
            near |= close
        elif kind == "polygon":
            inside, close = polygon_reference(xc, yc, value)
            occupied |= inside
            near |= close
        else:  # pragma: no cover - test data only
            raise AssertionError(kind)
    return occupied, near


def shapes(width, height, obstacles, name="t"):
    return parse_shapes({"name": name, "width": width, "height": height, "obstacles": obstacles}, "<test>")


# --------------------------------------------------------------------------- cell counts


@pytest.mark.parametrize(
    ("length", "h", "expected"),
    [
        (2.0, 0.01, 200),   # the spec's example
        (2.1, 0.01, 210),   # 2.1 / 0.01 = 210.00000000000003 in floats: tolerance, not 211
        (1.5, 0.04, 38),    # 37.5 -> ceil
        (0.3, 0.1, 3),      # 2.9999999999999996 in floats
        (0.7, 0.1, 7),      # 6.999999999999999 in floats
        (1.5, 0.07, 22),    # 21.43 -> ceil
        (20.0, 0.1, 200),
        (0.005, 0.01, 1),   # shorter than one cell
        (1.0 + 1e-6, 0.01, 101),  # well above the tolerance: one more cell
    ],
)
def test_n_cells_matches_ceil_with_tolerance(length, h, expected):
    assert expected_cells(length, h) == expected  # the reference agrees with the hand values
    assert n_cells(length, h) == expected


@pytest.mark.parametrize(
    ("width", "height", "h", "shape"),
    [(2.0, 2.0, 0.01, (200, 200)), (1.5, 2.1, 0.01, (210, 150)), (1.5, 2.1, 0.04, (53, 38)), (2.1, 1.5, 0.04, (38, 53))],
)
def test_rasterize_shape_is_ceil_of_size_over_resolution(width, height, h, shape):
    occ = rasterize(shapes(width, height, []), h)
    assert occ.occupied.shape == shape
    assert occ.grid.shape == shape
    assert occ.grid.origin == (0.0, 0.0)
    assert occ.grid.resolution == h
    assert occ.occupied.dtype == bool


@given(
    length=st.floats(0.05, 30.0, allow_nan=False),
    h=st.sampled_from([0.01, 0.02, 0.025, 0.03, 0.04, 0.05, 0.07, 0.1, 0.25]),
)
def test_n_cells_property(length, h):
    assert n_cells(length, h) == expected_cells(length, h)


def test_default_resolution_of_two_metre_domain_is_one_centimetre():
    dom = shapes(2.0, 2.0, [])
    assert dom.default_resolution == pytest.approx(0.01, rel=1e-12)
    assert rasterize(dom).occupied.shape == (200, 200)


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan"), float("inf")])
def test_rasterize_rejects_bad_resolution(bad):
    with pytest.raises(DomainError, match="resolution"):
        rasterize(shapes(2.0, 2.0, []), bad)


# --------------------------------------------------------------------------- cell coverage convention


@pytest.mark.parametrize("h", [0.01, 0.02, 0.03, 0.04, 0.05, 0.07, 0.1])
@pytest.mark.parametrize("origin", [(0.0, 0.0), (-1.25, 3.5), (0.05, 0.05)])
def test_lower_left_corner_of_a_cell_maps_to_that_cell(h, origin):
    grid = Grid(h, origin, (60, 70))
    ix = np.arange(grid.nx)
    iy = np.arange(grid.ny)
    # The grid's own corners x0 + ix*h ...
    got_iy, got_ix = grid.index_of(origin[0] + h * ix, np.full(ix.shape, origin[1] + h * 3))
    np.testing.assert_array_equal(got_ix, ix)
    np.testing.assert_array_equal(got_iy, 3)
    got_iy, _ = grid.index_of(np.full(iy.shape, origin[0]), origin[1] + h * iy)
    np.testing.assert_array_equal(got_iy, iy)
    # ... and the same corners written in decimal (0.7 at h = 0.1 is the corner of cell 7).
    dec = np.array([float(Decimal(repr(origin[0])) + Decimal(int(i)) * Decimal(repr(h))) for i in ix])
    _, got_ix = grid.index_of(dec, np.full(ix.shape, origin[1]))
    np.testing.assert_array_equal(got_ix, ix)


@pytest.mark.parametrize("h", [0.01, 0.05, 0.1])
def test_cells_are_half_open(h):
    grid = domain_grid(shapes(2.0, 2.0, []), h)
    ix = np.arange(1, grid.nx - 1)
    corner = h * ix
    y = np.full(ix.shape, 0.5 * h)
    # Strictly inside the cell, or at its centre: that cell.
    np.testing.assert_array_equal(grid.index_of(corner + 1e-6 * h, y)[1], ix)
    np.testing.assert_array_equal(grid.index_of(h * (ix + 0.5), y)[1], ix)
    # Just below the lower edge: the previous cell; the upper edge belongs to the next cell.
    np.testing.assert_array_equal(grid.index_of(corner - 1e-6 * h, y)[1], ix - 1)
    np.testing.assert_array_equal(grid.index_of(h * (ix + 1), y)[1], ix + 1)


def test_grid_edges_and_centres_follow_the_convention():
    grid = domain_grid(shapes(1.5, 2.1, []), 0.04)
    assert grid.shape == (53, 38)
    np.testing.assert_allclose(grid.x_edges, 0.04 * np.arange(39), rtol=0, atol=1e-12)
    np.testing.assert_allclose(grid.y_centers, 0.04 * (np.arange(53) + 0.5), rtol=0, atol=1e-12)
    assert grid.extent == pytest.approx((0.0, 38 * 0.04, 0.0, 53 * 0.04), abs=1e-12)


@given(
    h=st.sampled_from([0.01, 0.02, 0.03, 0.04, 0.05, 0.07, 0.1, 0.2]),
    x0=st.floats(-10, 10, allow_nan=False),
    ix=st.integers(0, 2000),
)
def test_lower_left_corner_property(h, x0, ix):
    grid = Grid(h, (x0, x0), (2001, 2001))
    corner = x0 + ix * h
    iy_got, ix_got = grid.index_of(corner, corner)
    assert (int(iy_got), int(ix_got)) == (ix, ix)


# --------------------------------------------------------------------------- obstacles


def test_row_zero_is_lowest_y():
    # A strip along y = 0 occupies row 0 only; a strip along the top occupies the last row only.
    occ = rasterize(shapes(2.0, 2.0, [{"rectangle": [0.0, 0.0, 2.0, 0.1]}]), 0.1).occupied
    assert occ.shape == (20, 20)
    assert occ[0].all()
    assert not occ[1:].any()
    occ = rasterize(shapes(2.0, 2.0, [{"rectangle": [0.0, 1.9, 2.0, 2.0]}]), 0.1).occupied
    assert occ[19].all()
    assert not occ[:19].any()


def test_columns_are_x():
    # A tall thin obstacle at small x occupies column 0 only (arrays are [iy, ix]).
    occ = rasterize(shapes(2.0, 1.0, [{"rectangle": [0.0, 0.0, 0.1, 1.0]}]), 0.1).occupied
    assert occ.shape == (10, 20)
    assert occ[:, 0].all()
    assert not occ[:, 1:].any()


def test_small_obstacle_near_origin_lands_in_low_rows_and_columns():
    occ = rasterize(shapes(2.0, 2.0, [{"circle": {"center": [0.25, 0.15], "radius": 0.105}}]), 0.1).occupied
    iy, ix = np.nonzero(occ)
    # Centres within 0.105 of (0.25, 0.15): the centre cell (row 1, column 2) and its four
    # neighbours at distance 0.1; the diagonal ones are 0.141 away.
    assert set(zip(iy.tolist(), ix.tolist())) == {(0, 2), (1, 1), (1, 2), (1, 3), (2, 2)}


def test_cell_centre_decides_occupancy():
    # The rectangle covers most of cell (0, 0) but not its centre (0.05, 0.05); it does cover
    # the centre of cell (1, 1) (0.15, 0.15) while touching only part of that cell.
    occ = rasterize(shapes(1.0, 1.0, [{"rectangle": [0.051, 0.051, 0.16, 0.16]}]), 0.1).occupied
    assert not occ[0, 0]
    assert occ[1, 1]
    assert occ.sum() == 1


def test_obstacle_boundary_is_closed():
    # Centres lying exactly on a rectangle's edge count as inside (closed obstacles).
    # Cell centres 0.125, 0.375, ... are exact binary fractions, as are the rectangle's edges.
    occ = rasterize(shapes(1.0, 1.0, [{"rectangle": [0.375, 0.375, 0.625, 0.625]}]), 0.25).occupied
    expected = np.zeros((4, 4), dtype=bool)
    expected[1:3, 1:3] = True
    np.testing.assert_array_equal(occ, expected)


def test_cells_past_the_domain_edge_are_occupied():
    # 1.5 / 0.07 -> 22 columns: the last column's centre (1.505) is outside the box.
    occ = rasterize(shapes(1.5, 1.4, []), 0.07).occupied
    assert occ.shape == (20, 22)
    assert occ[:, -1].all()
    assert not occ[:, :-1].any()


CASES = {
    "rect": (2.0, 2.0, [{"rectangle": [0.35, 0.35, 0.75, 0.8]}]),
    "circle": (2.0, 2.0, [{"circle": {"center": [1.0, 1.0], "radius": 0.3}}]),
    "triangle": (2.0, 2.0, [{"polygon": [[0.9, 1.25], [1.6, 1.3], [1.2, 1.7]]}]),
    "concave": (2.0, 2.0, [{"polygon": [[0.2, 0.2], [1.8, 0.2], [1.8, 1.8], [1.0, 0.6], [0.2, 1.8]]}]),
    "mixed-arena": (1.5, 2.1, [{"rectangle": [0.3, 0.5, 0.6, 0.9]}, {"rectangle": [0.9, 1.2, 1.2, 1.6]},
                               {"circle": {"center": [0.75, 1.9], "radius": 0.15}}]),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("h", [0.01, 0.04, 0.07])
def test_obstacle_cells_match_independent_reference(case, h):
    width, height, obstacles = CASES[case]
    occ = rasterize(shapes(width, height, obstacles), h)
    ref, near = reference_occupancy(width, height, h, obstacles)
    assert occ.occupied.shape == ref.shape
    mismatch = (occ.occupied != ref) & ~near
    assert not mismatch.any(), f"{mismatch.sum()} cells differ, e.g. {np.argwhere(mismatch)[:5].tolist()}"
    np.testing.assert_array_equal(occ.free, ~occ.occupied)


def test_circle_cells_match_analytic_distance():
    # Away from the circle itself, floats decide exactly like the analytic test.
    occ = rasterize(shapes(2.0, 2.0, [{"circle": {"center": [1.0, 1.0], "radius": 0.3}}]), 0.01).occupied
    xc, yc = np.meshgrid(centres(200, 0.01), centres(200, 0.01))
    d = np.hypot(xc - 1.0, yc - 1.0)
    assert occ[d < 0.3 - 1e-9].all()
    assert not occ[d > 0.3 + 1e-9].any()
    # The disc's area is about pi r^2.
    assert occ.sum() * 1e-4 == pytest.approx(math.pi * 0.09, rel=0.01)


def test_polygon_cells_match_matplotlib_path():
    from matplotlib.path import Path as MplPath

    verts = [[0.2, 0.2], [1.8, 0.2], [1.8, 1.8], [1.0, 0.6], [0.2, 1.8]]
    occ = rasterize(shapes(2.0, 2.0, [{"polygon": verts}]), 0.01).occupied
    xc, yc = np.meshgrid(centres(200, 0.01), centres(200, 0.01))
    pts = np.column_stack([xc.ravel(), yc.ravel()])
    path = MplPath(verts + [verts[0]], closed=True)
    inner = path.contains_points(pts, radius=-1e-9).reshape(xc.shape)  # shrunk: surely inside
    outer = path.contains_points(pts, radius=1e-9).reshape(xc.shape)   # grown: maybe inside
    lo, hi = np.minimum(inner, outer), np.maximum(inner, outer)  # radius sign depends on orientation
    assert occ[lo].all()
    assert not occ[~hi].any()


@pytest.mark.parametrize("name", ["arena", "square-1", "square-3", "square-4", "large"])
def test_presets_rasterise_like_the_reference(name):
    import yaml

    from swarmtopo.domain import preset_path

    raw = yaml.safe_load(preset_path(name).read_text(encoding="utf-8"))
    dom = load_domain(name)
    occ = rasterize(dom)
    h = occ.grid.resolution
    ref, near = reference_occupancy(raw["width"], raw["height"], h, raw["obstacles"])
    assert occ.occupied.shape == ref.shape
    assert not ((occ.occupied != ref) & ~near).any()


# --------------------------------------------------------------------------- properties


@st.composite
def rect_domains(draw):
    width = draw(st.floats(0.2, 3.0))
    height = draw(st.floats(0.2, 3.0))
    h = draw(st.sampled_from([0.01, 0.02, 0.03, 0.05, 0.07, 0.1]))
    rects = []
    for _ in range(draw(st.integers(0, 4))):
        xs = sorted(draw(st.lists(st.floats(0.0, width), min_size=2, max_size=2, unique=True)))
        ys = sorted(draw(st.lists(st.floats(0.0, height), min_size=2, max_size=2, unique=True)))
        rects.append({"rectangle": [xs[0], ys[0], xs[1], ys[1]]})
    return width, height, h, rects


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rect_domains())
def test_random_rectangles_match_analytic_test(case):
    width, height, h, rects = case
    nx, ny = expected_cells(width, h), expected_cells(height, h)
    xc, yc = np.meshgrid(centres(nx, h), centres(ny, h))
    ref = ~((xc >= 0) & (xc <= width) & (yc >= 0) & (yc <= height))
    for r in rects:
        ref |= rect_reference(xc, yc, r["rectangle"])
    dom = shapes(width, height, rects)
    if ref.all():  # obstacles cover every cell centre
        with pytest.raises(DomainError, match="no free cell"):
            rasterize(dom, h)
        return
    occ = rasterize(dom, h).occupied
    assert occ.shape == (ny, nx)
    np.testing.assert_array_equal(occ, ref)


def test_obstacle_covering_everything_is_an_error():
    with pytest.raises(DomainError, match="no free cell"):
        rasterize(shapes(0.5, 0.5, [{"rectangle": [0.0, 0.0, 0.5, 0.5]}]), 0.01)


@st.composite
def triangle_domains(draw):
    pt = st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
    a, b, c = draw(pt), draw(pt), draw(pt)
    # Non-degenerate: twice the area well above zero.
    area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    assume(abs(area2) > 1e-3)
    h = draw(st.sampled_from([0.025, 0.05, 0.1]))
    return h, [list(a), list(b), list(c)]


@settings(max_examples=40, deadline=None)
@given(triangle_domains())
def test_random_triangles_match_exact_test(case):
    h, verts = case
    occ = rasterize(shapes(1.0, 1.0, [{"polygon": verts}]), h).occupied
    n = expected_cells(1.0, h)
    xc, yc = np.meshgrid(centres(n, h), centres(n, h))
    inside, near = polygon_reference(xc, yc, verts)
    pieces = ndimage.label(inside, structure=ndimage.generate_binary_structure(2, 1))[1]
    assume(not near.any() or pieces <= 1)
    if pieces <= 1:  # centre sampling keeps the triangle's topology: it is the rule
        mismatch = (occ != inside) & ~near
        assert not mismatch.any(), np.argwhere(mismatch)[:5].tolist()
        return
    # a split raster takes the cells the triangle touches: one 4-connected piece holding the
    # centre-sampled cells, every added cell within half a cell diagonal of the triangle
    assert ndimage.label(occ, structure=ndimage.generate_binary_structure(2, 1))[1] == 1
    assert occ[inside].all()
    added = occ & ~inside
    assert (distance_to_polygon(xc, yc, verts)[added] <= h * math.sqrt(0.5) + 1e-12).all()


def test_a_sharp_tip_split_by_centre_sampling_stays_one_obstacle():
    # a sliver convex polygon from a regime-sweep domain: at 1 cm its centre-sampled tip cell
    # touches the rest only at a corner, which made the true map count two obstacles
    verts = [[0.7542, 0.2465], [0.7725, 0.5349], [0.8206, 0.6741], [0.9403, 0.7466], [1.0161, 0.6236],
             [1.0244, 0.5430]]
    h = 0.01
    xc, yc = np.meshgrid(centres(200, h), centres(200, h))
    inside, _ = polygon_reference(xc, yc, verts)
    cross = ndimage.generate_binary_structure(2, 1)
    assert ndimage.label(inside, structure=cross)[1] > 1  # the case this test is about
    occ = rasterize(shapes(2.0, 2.0, [{"polygon": verts}]), h).occupied
    assert ndimage.label(occ, structure=cross)[1] == 1
    assert occ[inside].all()
    assert (distance_to_polygon(xc, yc, verts)[occ] <= h * math.sqrt(0.5) + 1e-12).all()


def test_an_obstacle_below_the_resolution_stays_out_of_the_raster():
    occ = rasterize(shapes(1.0, 1.0, [{"rectangle": [0.51, 0.51, 0.54, 0.54]}]), 0.1).occupied
    assert not occ.any()


@settings(max_examples=40, deadline=None)
@given(
    cx=st.floats(0.3, 1.7), cy=st.floats(0.3, 1.7), r=st.floats(0.01, 0.3),
    h=st.sampled_from([0.01, 0.02, 0.05]),
)
def test_random_circles_match_analytic_test(cx, cy, r, h):
    occ = rasterize(shapes(2.0, 2.0, [{"circle": {"center": [cx, cy], "radius": r}}]), h).occupied
    n = expected_cells(2.0, h)
    xc, yc = np.meshgrid(centres(n, h), centres(n, h))
    inside, near = circle_reference(xc, yc, (cx, cy), r)
    assert not ((occ != inside) & ~near).any()


@pytest.mark.parametrize(("length", "h"), [(2.0, 1e-320), (1e308, 1e-3)])
def test_cell_count_overflow_is_a_parameter_error(length, h):
    """A ratio that overflows to inf is a clear error, not an OverflowError from round()."""
    from swarmtopo.errors import ParameterError

    with pytest.raises(ParameterError, match="resolution"):
        n_cells(length, h)
    with pytest.raises(ParameterError, match="overflows"):
        rasterize(shapes(2.0, 2.0, []), 1e-320)
