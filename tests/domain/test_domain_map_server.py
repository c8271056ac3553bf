"""ROS map_server maps: synthetic images with known pixel patterns, and the real maps in shared/.

Expected values are worked out by hand from the pixel patterns written here, following the
map_server conventions: image row 0 is the top, ``origin`` is the lower-left pixel, and with
``negate: 0`` the occupancy is ``p = (255 - v) / 255``, free when ``p < free_thresh`` (strict).
"""

from __future__ import annotations

from decimal import Decimal

import numpy as np
import pytest
import yaml
from PIL import Image
from scipy import ndimage

from swarmtopo.domain import domain_grid, load_domain, rasterize

FREE, OCC, UNKNOWN = 254, 0, 205


def write_map(tmp_path, pixels, *, image="map.pgm", pil_mode=None, name="map", **fields):
    """Save `pixels` (image rows top-down) and a map_server YAML referring to it."""
    arr = np.asarray(pixels, dtype=np.uint8)
    img = Image.fromarray(arr) if pil_mode is None else Image.fromarray(arr).convert(pil_mode)
    img.save(tmp_path / image)
    data = {"image": image, "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}
    data.update(fields)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_top_image_row_is_highest_y(tmp_path):
    pixels = np.full((3, 4), FREE)
    pixels[0, 1] = OCC   # top row, second column
    pixels[2, 3] = OCC   # bottom row, last column
    dom = load_domain(write_map(tmp_path, pixels))
    assert dom.native_resolution == 0.1
    assert dom.origin == (0.0, 0.0)
    assert dom.width == pytest.approx(0.4, abs=1e-12)
    assert dom.height == pytest.approx(0.3, abs=1e-12)
    occ = rasterize(dom)
    assert occ.occupied.shape == (3, 4)
    expected = np.zeros((3, 4), dtype=bool)
    expected[2, 1] = True  # grid row 2 is the highest y
    expected[0, 3] = True  # grid row 0 is the lowest y
    np.testing.assert_array_equal(occ.occupied, expected)
    assert not dom.is_free(0.15, 0.25)
    assert dom.is_free(0.15, 0.05)
    assert not dom.is_free(0.35, 0.05)
    assert dom.is_free(0.35, 0.25)


def test_origin_offset_and_bounding_box_of_free_pixels(tmp_path):
    pixels = np.full((6, 8), OCC)
    pixels[1:4, 2:6] = FREE      # image rows 1..3 (from the top), columns 2..5
    pixels[2, 3] = OCC           # a hole in the free block
    pixels[4, 6] = UNKNOWN       # unknown pixels do not extend the domain
    dom = load_domain(write_map(tmp_path, pixels, resolution=0.5, origin=[-1.0, 2.0, 0.0]))
    # Columns 2..5 -> x in [-1 + 2*0.5, -1 + 6*0.5] = [0, 2]; image rows 1..3 of 6 are grid
    # rows 2..4 from the bottom -> y in [2 + 2*0.5, 2 + 5*0.5] = [3, 4.5].
    assert dom.origin == (0.0, 3.0)
    assert (dom.width, dom.height) == (2.0, 1.5)
    assert dom.bounds == (0.0, 3.0, 2.0, 4.5)
    occ = rasterize(dom)
    assert occ.grid.origin == (0.0, 3.0)
    assert occ.grid.shape == (3, 4)
    expected = np.zeros((3, 4), dtype=bool)
    expected[1, 1] = True  # image (row 2, col 3) -> grid row 6-1-2 = 3, minus 2 for the crop; col 3-2
    np.testing.assert_array_equal(occ.occupied, expected)
    # Outside the cropped box is not free, even over free pixels' neighbours.
    assert not dom.is_free(-0.25, 3.25)
    assert dom.is_free(0.25, 3.25)


def test_raster_keeps_the_whole_image_flipped(tmp_path):
    pixels = np.array([[OCC, FREE, FREE], [FREE, UNKNOWN, OCC]])
    dom = load_domain(write_map(tmp_path, pixels))
    np.testing.assert_array_equal(dom.raster.free, [[True, False, False], [False, True, True]])
    assert dom.raster.origin == (0.0, 0.0)


def test_free_threshold_is_strict(tmp_path):
    # free_thresh 0.2: v = 204 gives p = 51/255 = 0.2 exactly (unknown, an obstacle); v = 205
    # gives p = 50/255 < 0.2 (free). v = 89 gives p = 0.651 > 0.65 (occupied).
    assert (255.0 - 204.0) / 255.0 == 0.2
    pixels = np.array([[255, 204, 205, 0, 89, 254]])
    dom = load_domain(write_map(tmp_path, pixels, free_thresh=0.2, occupied_thresh=0.65))
    np.testing.assert_array_equal(dom.raster.free[0], [True, False, True, False, False, True])
    np.testing.assert_array_equal(rasterize(dom).occupied[0], [False, True, False, True, True, False])


def test_threshold_equal_to_pixel_value_at_default_thresholds(tmp_path):
    # The standard unknown grey 205 has p = 50/255 = 0.19608 > 0.196: unknown, not free. With
    # free_thresh exactly 50/255 it is still not free (strict); just above, it is free.
    pixels = np.array([[FREE, UNKNOWN, FREE]])
    for thresh, free_mid in [(0.196, False), (50 / 255, False), (0.1961, True)]:
        dom = load_domain(write_map(tmp_path, pixels, free_thresh=thresh))
        assert bool(dom.raster.free[0, 1]) is free_mid, thresh


def test_negate_one_inverts_the_grey_levels(tmp_path):
    # negate 1: p = v / 255, so 0 is free and 255 occupied; v = 51 is exactly free_thresh 0.2.
    pixels = np.array([[0, 51, 50, 255, 166, 1]])
    dom = load_domain(write_map(tmp_path, pixels, negate=1, free_thresh=0.2, occupied_thresh=0.65))
    np.testing.assert_array_equal(dom.raster.free[0], [True, False, True, False, False, True])
    # The same map written in normal polarity gives the same free pixels.
    normal = load_domain(write_map(tmp_path, 255 - pixels, image="n.pgm", name="n", negate=0,
                                   free_thresh=0.2, occupied_thresh=0.65))
    np.testing.assert_array_equal(normal.raster.free, dom.raster.free)


@pytest.mark.parametrize("value", [UNKNOWN, 128, 100, 200])
def test_unknown_pixels_are_obstacles(tmp_path, value):
    pixels = np.full((3, 3), FREE)
    pixels[1, 1] = value
    occ = rasterize(load_domain(write_map(tmp_path, pixels)))
    expected = np.zeros((3, 3), dtype=bool)
    expected[1, 1] = True
    np.testing.assert_array_equal(occ.occupied, expected)


@pytest.mark.parametrize("map_mode", ["trinary", "scale"])
def test_mode_does_not_change_free_pixels(tmp_path, map_mode):
    pixels = np.array([[FREE, UNKNOWN, 128, OCC, 230, FREE]])
    dom = load_domain(write_map(tmp_path, pixels, mode=map_mode))
    np.testing.assert_array_equal(dom.raster.free[0], [True, False, False, False, True, True])


PATTERN = np.array([
    [FREE, FREE, OCC, FREE],
    [FREE, UNKNOWN, OCC, FREE],
    [OCC, FREE, FREE, FREE],
])
PATTERN_FREE_BOTTOM_UP = np.array([
    [False, True, True, True],
    [True, False, False, True],
    [True, True, False, True],
])


@pytest.mark.parametrize(
    ("image", "pil_mode"),
    [("m.pgm", None), ("m.png", None), ("m.png", "RGB"), ("m.png", "RGBA"), ("m.png", "LA"), ("m.png", "P"),
     ("m.bmp", None)],
)
def test_image_formats_agree(tmp_path, image, pil_mode):
    dom = load_domain(write_map(tmp_path, PATTERN, image=image, pil_mode=pil_mode))
    np.testing.assert_array_equal(dom.raster.free, PATTERN_FREE_BOTTOM_UP)


def test_colour_png(tmp_path):
    # Colour pixels: near-white shades are free, saturated and dark colours are not.
    rgb = np.array([
        [[254, 254, 254], [250, 245, 255], [255, 0, 0]],
        [[0, 0, 255], [20, 20, 20], [240, 250, 235]],
    ], dtype=np.uint8)
    Image.fromarray(rgb, "RGB").save(tmp_path / "colour.png")
    path = tmp_path / "colour.yaml"
    path.write_text(yaml.safe_dump({"image": "colour.png", "resolution": 0.1, "origin": [0, 0, 0], "negate": 0,
                                    "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
    dom = load_domain(path)
    np.testing.assert_array_equal(dom.raster.free, [[False, False, True], [True, True, False]])


def test_bilevel_png(tmp_path):
    # A 1-bit image (mode "1"): white is free, black occupied.
    bits = np.array([[1, 1, 0], [0, 1, 1]], dtype=bool)
    Image.fromarray(bits).save(tmp_path / "bits.png")
    with Image.open(tmp_path / "bits.png") as img:
        assert img.mode == "1"
    path = tmp_path / "bits.yaml"
    path.write_text(yaml.safe_dump({"image": "bits.png", "resolution": 0.1, "origin": [0, 0, 0], "negate": 0,
                                    "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
    np.testing.assert_array_equal(load_domain(path).raster.free, bits[::-1])


def test_plain_ascii_pgm(tmp_path):
    (tmp_path / "plain.pgm").write_text("P2\n# a comment\n3 2\n255\n254 0 254\n205 254 254\n", encoding="ascii")
    path = tmp_path / "plain.yaml"
    path.write_text(yaml.safe_dump({"image": "plain.pgm", "resolution": 0.1, "origin": [0, 0, 0], "negate": 0,
                                    "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
    np.testing.assert_array_equal(load_domain(path).raster.free, [[False, True, True], [True, False, True]])


def test_image_path_relative_to_yaml_and_absolute(tmp_path, monkeypatch):
    sub = tmp_path / "maps"
    sub.mkdir()
    path = write_map(sub, PATTERN)
    monkeypatch.chdir(tmp_path)  # the image is found beside the YAML, not in the cwd
    assert load_domain(path).raster.free.shape == (3, 4)
    abs_yaml = tmp_path / "abs.yaml"
    abs_yaml.write_text(yaml.safe_dump({"image": str(sub / "map.pgm"), "resolution": 0.1, "origin": [0, 0, 0],
                                        "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}))
    np.testing.assert_array_equal(load_domain(abs_yaml).raster.free, PATTERN_FREE_BOTTOM_UP)


def test_pixel_corners_belong_to_their_pixel(tmp_path):
    # Checkerboard at 0.05 m: the lower-left corner of every pixel, written in decimal
    # (0.35 is 0.35, not 7 * 0.05), is free exactly when that pixel is.
    n = 30
    board = np.indices((n, n)).sum(axis=0) % 2 == 0
    dom = load_domain(write_map(tmp_path, np.where(board, FREE, OCC), resolution=0.05))
    assert dom.bounds == pytest.approx((0.0, 0.0, 1.5, 1.5), abs=1e-12)
    iy, ix = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    corner = np.vectorize(lambda i: float(Decimal(int(i)) * Decimal("0.05")))
    got = dom.is_free(corner(ix), corner(iy))
    np.testing.assert_array_equal(got, board[::-1])


def test_rasterize_map_at_native_resolution_matches_pixels(tmp_path):
    rng = np.random.default_rng(7)
    pixels = rng.choice([FREE, OCC, UNKNOWN], size=(17, 23), p=[0.6, 0.3, 0.1])
    pixels[0, 0] = pixels[-1, -1] = FREE  # bounding box is the whole image
    dom = load_domain(write_map(tmp_path, pixels, resolution=0.05, origin=[1.0, -2.0, 0.0]))
    occ = rasterize(dom)
    assert occ.grid == domain_grid(dom)
    assert occ.grid.origin == (1.0, -2.0)
    assert occ.grid.shape == (17, 23)
    np.testing.assert_array_equal(occ.occupied, (pixels != FREE)[::-1])


# --------------------------------------------------------------------------- real maps


def _independent_free(maps_dir, stem):
    """Free pixels (row 0 = lowest y) of a shared map, read here with Pillow and the YAML."""
    meta = yaml.safe_load((maps_dir / f"{stem}.yaml").read_text(encoding="utf-8"))
    with Image.open(maps_dir / meta["image"]) as img:
        v = np.asarray(img.convert("L"), dtype=np.float64)
    p = v / 255.0 if meta["negate"] else (255.0 - v) / 255.0
    return meta, (p < meta["free_thresh"])[::-1]


def test_movingai_arena(shared_maps_dir):
    meta, free = _independent_free(shared_maps_dir, "movingai-arena")
    rows = np.nonzero(free.any(axis=1))[0]
    cols = np.nonzero(free.any(axis=0))[0]
    res = meta["resolution"]
    dom = load_domain(shared_maps_dir / "movingai-arena.yaml")
    assert dom.name == "movingai-arena"
    assert dom.native_resolution == res == 0.05
    assert dom.origin == pytest.approx((meta["origin"][0] + cols[0] * res, meta["origin"][1] + rows[0] * res))
    assert dom.width == pytest.approx((cols[-1] - cols[0] + 1) * res)
    assert dom.height == pytest.approx((rows[-1] - rows[0] + 1) * res)
    occ = rasterize(dom)
    crop = free[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
    np.testing.assert_array_equal(occ.free, crop)
    # About five interior obstacles: 4-connected occupied components off the grid boundary.
    labels, n = ndimage.label(occ.occupied)  # default structure: 4-connectivity
    border = set(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]).tolist()) - {0}
    interior = n - len(border)
    assert 4 <= interior <= 6
    assert interior == 5


def test_depot_loads(shared_maps_dir):
    meta, free = _independent_free(shared_maps_dir, "depot")
    dom = load_domain(shared_maps_dir / "depot.yaml")
    assert dom.name == "depot"
    assert dom.native_resolution == 0.05
    rows = np.nonzero(free.any(axis=1))[0]
    cols = np.nonzero(free.any(axis=0))[0]
    assert dom.width == pytest.approx((cols[-1] - cols[0] + 1) * 0.05)
    assert dom.height == pytest.approx((rows[-1] - rows[0] + 1) * 0.05)
    occ = rasterize(dom)
    assert occ.free.sum() == free.sum()
    np.testing.assert_array_equal(occ.free, free[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1])


def test_transparent_pixels_are_unknown(tmp_path):
    # The loader treats fully transparent pixels as unknown: in RGBA and in palette images.
    rgba = np.zeros((1, 3, 4), dtype=np.uint8)
    rgba[..., :3] = FREE
    rgba[..., 3] = [255, 0, 255]
    Image.fromarray(rgba, "RGBA").save(tmp_path / "rgba.png")
    grey = np.array([[FREE, 230, FREE]], dtype=np.uint8)
    pal = Image.fromarray(grey).convert("P")
    pal.save(tmp_path / "pal.png", transparency=int(np.asarray(pal)[0, 1]))
    for image in ("rgba.png", "pal.png"):
        path = tmp_path / f"{image}.yaml"
        path.write_text(yaml.safe_dump({"image": image, "resolution": 0.1, "origin": [0, 0, 0], "negate": 0,
                                        "occupied_thresh": 0.65, "free_thresh": 0.196}), encoding="utf-8")
        np.testing.assert_array_equal(load_domain(path).raster.free, [[True, False, True]], err_msg=image)


def test_resolution_in_exponent_notation(tmp_path):
    """map_server YAML read by yaml-cpp (YAML 1.2) may write ``resolution: 5e-2``."""
    path = write_map(tmp_path, np.full((2, 3), FREE))
    text = path.read_text(encoding="utf-8")
    lines = [("resolution: 5e-2" if line.startswith("resolution:") else line) for line in text.splitlines()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    dom = load_domain(path)
    assert dom.native_resolution == 0.05
    assert rasterize(dom).occupied.shape == (2, 3)


@pytest.mark.parametrize("name", ["depot", "movingai-arena", "movingai-ost003d"])
@pytest.mark.parametrize("resolution", [None, 0.037, 0.1, 0.5])
def test_separable_raster_lookup_equals_the_point_test(name, resolution, shared_maps_dir):
    # rasterize looks a map_server map up once per row and column; the reference asks the
    # domain's own point test at every cell centre
    dom = load_domain(str(shared_maps_dir / f"{name}.yaml"))
    grid = domain_grid(dom, resolution)
    xc, yc = grid.centers()
    np.testing.assert_array_equal(rasterize(dom, resolution).occupied, ~dom.is_free(xc, yc))


def test_separable_raster_lookup_on_an_offset_random_map(tmp_path):
    rng = np.random.default_rng(3)
    img = np.where(rng.random((37, 53)) < 0.3, 0, 254).astype(np.uint8)
    Image.fromarray(img).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [-1.3, 2.07, 0.0]\nnegate: 0\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    dom = load_domain(str(tmp_path / "m.yaml"))
    for h in (None, 0.013, 0.05, 0.071, 0.2):
        grid = domain_grid(dom, h)
        xc, yc = grid.centers()
        np.testing.assert_array_equal(rasterize(dom, h).occupied, ~dom.is_free(xc, yc))
