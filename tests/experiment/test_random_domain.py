"""Random domains of the regime sweep: passages measured with shapely, determinism, ranges and kinds."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

from swarmtopo.domain import Circle, Polygon, Rectangle, rasterize
from swarmtopo.errors import ParameterError
from swarmtopo.evaluate import ground_truth
from swarmtopo.experiment import OBSTACLE_KINDS, free_area, random_domain

SEEDS = range(60)
GAP = 0.15


def _domains(**kw):
    return [random_domain(s, **kw) for s in SEEDS]


def _attached(o, d) -> bool:
    return isinstance(o, Rectangle) and (o.xmin == 0 or o.ymin == 0 or o.xmax == d.width or o.ymax == d.height)


def _kind(o, d) -> str:
    if isinstance(o, Circle):
        return "circle"
    if isinstance(o, Rectangle):
        return "attached" if _attached(o, d) else "rectangle"
    g = shapely.Polygon(o.vertices)
    return "convex" if math.isclose(g.area, g.convex_hull.area, rel_tol=1e-12) else "concave"


def _distance(a, b) -> float:
    """Exact distance between two obstacles; a disc is its centre minus its radius."""
    if isinstance(a, Circle) and isinstance(b, Circle):
        return math.hypot(a.cx - b.cx, a.cy - b.cy) - a.radius - b.radius
    if isinstance(b, Circle):
        a, b = b, a
    if isinstance(a, Circle):
        return shapely.Point(a.cx, a.cy).distance(_exact(b)) - a.radius
    return _exact(a).distance(_exact(b))


def _exact(o):
    if isinstance(o, Rectangle):
        return shapely.box(o.xmin, o.ymin, o.xmax, o.ymax)
    return shapely.Polygon(o.vertices)


def _wall_gaps(o, d) -> list[float]:
    """Distances from an obstacle to the bottom, right, top and left walls."""
    if isinstance(o, Circle):
        x0, y0, x1, y1 = o.cx - o.radius, o.cy - o.radius, o.cx + o.radius, o.cy + o.radius
    else:
        x0, y0, x1, y1 = _exact(o).bounds
    return [y0, d.width - x1, d.height - y1, x0]


def test_the_same_seed_gives_the_same_domain_and_others_differ():
    a, b = random_domain(11), random_domain(np.random.default_rng(11))
    assert a.to_dict() == b.to_dict()
    assert random_domain(12).to_dict() != a.to_dict()


def test_every_passage_is_at_least_min_passage():
    for d in _domains():
        for a, b in itertools.combinations(d.obstacles, 2):
            assert _distance(a, b) >= GAP - 1e-9, (d.to_dict(), a, b)
        for o in d.obstacles:
            gaps = _wall_gaps(o, d)
            if _attached(o, d):  # touches one wall, keeps the gap to the three others
                assert sorted(gaps)[0] == 0 and sorted(gaps)[1] >= GAP - 1e-9
            else:
                assert min(gaps) >= GAP - 1e-9


def test_sizes_counts_and_box_are_within_the_ranges():
    counts = []
    for d in _domains():
        assert 1.5 <= d.width <= 4.0 and 1.5 <= d.height <= 4.0
        assert 1 <= len(d.obstacles) <= 8
        counts.append(len(d.obstacles))
        for o in d.obstacles:
            if isinstance(o, Circle):
                assert 0.2 - 1e-9 <= 2 * o.radius <= 0.6 + 1e-9
            else:
                x0, y0, x1, y1 = _exact(o).bounds
                assert 0.2 - 1e-9 <= x1 - x0 <= 0.6 + 1e-9 and 0.2 - 1e-9 <= y1 - y0 <= 0.6 + 1e-9
    assert min(counts) == 1 and max(counts) == 8  # the whole range occurs


def test_every_kind_occurs_and_a_fifth_of_the_rectangles_are_attached():
    kinds = [_kind(o, d) for d in _domains() for o in d.obstacles]
    assert {k: kinds.count(k) > 0 for k in ("rectangle", "attached", "circle", "convex", "concave")} == dict.fromkeys(
        ("rectangle", "attached", "circle", "convex", "concave"), True)
    rect = kinds.count("rectangle") + kinds.count("attached")
    assert 0.1 <= kinds.count("attached") / rect <= 0.35
    concave = [o for d in _domains() for o in d.obstacles if _kind(o, d) == "concave"]
    assert all(isinstance(o, Polygon) and len(o.vertices) == 6 for o in concave)  # L shapes


def test_options_restrict_the_draw():
    for d in _domains(kinds=("circle",), n_obstacles=(2, 3), width=(2.0, 2.5)):
        assert all(isinstance(o, Circle) for o in d.obstacles) and 2 <= len(d.obstacles) <= 3
        assert 2.0 <= d.width <= 2.5
    assert all(not _attached(o, d) for d in _domains(attached=0.0) for o in d.obstacles)


def test_the_rasterised_domain_has_the_free_standing_obstacles_as_interior_obstacles():
    for seed in range(8):
        d = random_domain(seed)
        occ = rasterize(d, 0.02)
        truth = ground_truth(occ.occupied, occ.grid)
        assert truth.n_obstacles == sum(1 for o in d.obstacles if not _attached(o, d))


@pytest.mark.parametrize("h", [0.01, 0.02])
def test_every_free_standing_obstacle_is_one_interior_obstacle_of_the_raster(h):
    # sharp tips of convex polygons once split into extra one-cell "obstacles" at 1 cm
    for seed in range(40):
        d = random_domain(seed)
        occ = rasterize(d, h)
        assert ground_truth(occ.occupied, occ.grid).n_obstacles == sum(1 for o in d.obstacles if not _attached(o, d))


def test_convex_polygons_are_no_slivers():
    # reference: the width of the polygon over 3,600 directions (the minimum lies on an edge normal)
    angles = np.linspace(0.0, np.pi, 3600, endpoint=False)
    dirs = np.c_[np.cos(angles), np.sin(angles)]
    widths = []
    for seed in range(60):
        for o in random_domain(seed, kinds=("convex",)).obstacles:
            proj = np.asarray(o.vertices) @ dirs.T
            widths.append(float((proj.max(axis=0) - proj.min(axis=0)).min()))
    assert widths and min(widths) >= 0.2 / 2 - 1e-9


def test_free_area_is_the_box_minus_the_obstacles():
    d = random_domain(4)
    exact = d.width * d.height - sum(math.pi * o.radius**2 if isinstance(o, Circle) else _exact(o).area
                                     for o in d.obstacles)
    assert free_area(d) == pytest.approx(exact, rel=1e-4)


@pytest.mark.parametrize(("kw", "pattern"), [
    ({"width": (2.0, 1.0)}, "width: expected low <= high"),
    ({"width": 2.0}, "width: expected a pair"),
    ({"n_obstacles": (1.5, 3)}, r"n_obstacles\[0\]: expected an integer"),
    ({"min_passage": -0.1}, "min_passage: expected a non-negative number"),
    ({"kinds": ("star",)}, "kinds: expected one of"),
    ({"kinds": ()}, "kinds: expected at least one"),
    ({"attached": 1.5}, r"attached: expected a number in \[0, 1\]"),
    ({"width": (0.4, 0.6)}, "so that one obstacle fits"),
])
def test_bad_options_raise_parameter_errors(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        random_domain(0, **kw)


def test_the_kinds_constant_lists_the_four_kinds():
    assert OBSTACLE_KINDS == ("rectangle", "circle", "convex", "concave")
