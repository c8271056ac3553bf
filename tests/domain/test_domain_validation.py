"""Every domain validation error: a DomainError whose message names the file and the field."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from swarmtopo.domain import load_domain
from swarmtopo.errors import DomainError, SwarmtopoError

GOOD = {"name": "d", "width": 2.0, "height": 1.0, "obstacles": []}
_DROP = object()  # marks a field left out of the file


def shapes_text(**fields):
    data = {**GOOD, **fields}
    lines = []
    for key, value in data.items():
        if value is _DROP:
            continue
        lines.append(f"{key}: {value}")
    return "\n".join(lines) + "\n"


def expect_error(path, *fragments):
    with pytest.raises(DomainError) as info:
        load_domain(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    rest = msg.replace(str(path), "<file>")  # the rule and field, not words of the tmp path
    for fragment in fragments:
        assert fragment in rest, f"{fragment!r} not in {rest!r}"
    assert "\n" not in msg
    return msg


# --------------------------------------------------------------------------- shapes files

SHAPES_CASES = {
    # id: (file text, fragments the message must contain)
    "unknown-key": (shapes_text(colour="red"), ["colour", "unknown"]),
    "unknown-key-in-circle": (
        shapes_text(obstacles="[{circle: {center: [1, 0.5], radius: 0.1, fill: 1}}]"), ["obstacles[0].circle", "fill"]),
    "unknown-obstacle-type": (shapes_text(obstacles="[{ellipse: [1, 2]}]"), ["obstacles[0]", "ellipse"]),
    "missing-width": (shapes_text(width=_DROP), ["width", "missing"]),
    "missing-height": (shapes_text(height=_DROP), ["height", "missing"]),
    "missing-obstacles": (shapes_text(obstacles=_DROP), ["obstacles", "missing"]),
    "zero-width": (shapes_text(width=0), ["width", "positive"]),
    "negative-height": (shapes_text(height=-1.5), ["height", "positive"]),
    "text-width": (shapes_text(width="two"), ["width", "number"]),
    "bool-height": (shapes_text(height="true"), ["height", "number"]),
    "inf-width": (shapes_text(width=".inf"), ["width"]),
    "zero-radius": (shapes_text(obstacles="[{circle: {center: [1, 0.5], radius: 0}}]"), ["obstacles[0].circle.radius"]),
    "circle-missing-radius": (shapes_text(obstacles="[{circle: {center: [1, 0.5]}}]"), ["obstacles[0].circle", "radius"]),
    "degenerate-rectangle": (shapes_text(obstacles="[{rectangle: [0.5, 0.2, 0.5, 0.8]}]"), ["obstacles[0].rectangle"]),
    "inverted-rectangle": (shapes_text(obstacles="[{rectangle: [0.9, 0.2, 0.5, 0.8]}]"), ["obstacles[0].rectangle"]),
    "short-rectangle": (shapes_text(obstacles="[{rectangle: [0.1, 0.2, 0.5]}]"), ["obstacles[0].rectangle"]),
    "self-intersecting-polygon": (
        shapes_text(obstacles="[{rectangle: [0.1, 0.1, 0.2, 0.2]}, {polygon: [[0.5, 0.2], [1.0, 0.8], [1.0, 0.2], [0.5, 0.8]]}]"),
        ["obstacles[1].polygon", "self-intersecting"]),
    "two-vertex-polygon": (shapes_text(obstacles="[{polygon: [[0.5, 0.2], [1.0, 0.8]]}]"), ["obstacles[0].polygon"]),
    "collinear-polygon": (shapes_text(obstacles="[{polygon: [[0.1, 0.1], [0.5, 0.5], [0.9, 0.9]]}]"), ["obstacles[0].polygon"]),
    "bad-vertex": (shapes_text(obstacles="[{polygon: [[0.1, 0.1], [0.5], [0.9, 0.2]]}]"), ["obstacles[0].polygon[1]"]),
    "rectangle-outside": (shapes_text(obstacles="[{rectangle: [1.5, 0.2, 2.5, 0.8]}]"), ["obstacles[0]", "outside"]),
    "rectangle-below": (shapes_text(obstacles="[{rectangle: [0.5, -0.1, 0.8, 0.8]}]"), ["obstacles[0]", "outside"]),
    "circle-outside": (
        shapes_text(obstacles="[{rectangle: [0.1, 0.1, 0.2, 0.2]}, {circle: {center: [1.0, 0.9], radius: 0.2}}]"),
        ["obstacles[1]", "outside"]),
    "polygon-outside": (shapes_text(obstacles="[{polygon: [[1.5, 0.5], [2.1, 0.5], [1.8, 0.9]]}]"), ["obstacles[0]", "outside"]),
    "obstacles-not-a-list": (shapes_text(obstacles="{rectangle: [0.1, 0.1, 0.2, 0.2]}"), ["obstacles", "list"]),
    "obstacle-with-two-shapes": (
        shapes_text(obstacles="[{rectangle: [0.1, 0.1, 0.2, 0.2], circle: {center: [1, 0.5], radius: 0.1}}]"), ["obstacles[0]"]),
    "empty-name": (shapes_text(name="''"), ["name"]),
}


@pytest.mark.parametrize("case", sorted(SHAPES_CASES))
def test_shapes_validation_errors(tmp_path, case):
    text, fragments = SHAPES_CASES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text, encoding="utf-8")
    expect_error(path, *fragments)


def test_malformed_yaml_names_file_and_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("width: 2\nheight: [1\nobstacles: []\n", encoding="utf-8")
    expect_error(path, "line", "YAML")


def test_top_level_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n", encoding="utf-8")
    expect_error(path, "mapping")


def test_missing_file(tmp_path):
    expect_error(tmp_path / "nowhere.yaml", "no such file")


def test_unknown_preset_names_the_presets():
    with pytest.raises(DomainError) as info:
        load_domain("no-such-preset")
    assert "no-such-preset" in str(info.value)
    assert "arena" in str(info.value)


def test_domain_error_is_a_swarmtopo_error():
    assert issubclass(DomainError, SwarmtopoError)


# --------------------------------------------------------------------------- map_server files


def write_map(tmp_path, pixels=None, image_file="map.pgm", **fields):
    """A map_server YAML beside a grey image; ``fields`` override the YAML (None drops one)."""
    if pixels is None:
        pixels = np.full((4, 5), 254, dtype=np.uint8)
        pixels[0, 0] = 0
    if not (tmp_path / image_file).exists():
        Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(tmp_path / image_file)
    data = {"image": image_file, "resolution": 0.05, "origin": "[0.0, 0.0, 0.0]", "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}
    data.update(fields)
    path = tmp_path / "map.yaml"
    path.write_text("".join(f"{k}: {v}\n" for k, v in data.items() if v is not None), encoding="utf-8")
    return path


MAP_CASES = {
    "unknown-key": ({"extra": 1}, ["extra", "unknown"]),
    "missing-resolution": ({"resolution": None}, ["resolution", "missing"]),
    "missing-origin": ({"origin": None}, ["origin", "missing"]),
    "missing-negate": ({"negate": None}, ["negate", "missing"]),
    "missing-thresholds": ({"free_thresh": None}, ["free_thresh", "missing"]),
    "zero-resolution": ({"resolution": 0}, ["resolution", "positive"]),
    "negative-resolution": ({"resolution": -0.05}, ["resolution", "positive"]),
    "bad-origin": ({"origin": "[0.0]"}, ["origin"]),
    "rotated-origin": ({"origin": "[0.0, 0.0, 0.5]"}, ["origin[2]", "yaw"]),
    "bad-negate": ({"negate": 2}, ["negate"]),
    "bad-mode": ({"mode": "fancy"}, ["mode", "fancy"]),
    "thresholds-swapped": ({"free_thresh": 0.7, "occupied_thresh": 0.3}, ["free_thresh", "occupied_thresh"]),
    "text-threshold": ({"occupied_thresh": "high"}, ["occupied_thresh"]),
    "empty-image-name": ({"image": "''"}, ["image"]),
}


@pytest.mark.parametrize("case", sorted(MAP_CASES))
def test_map_server_validation_errors(tmp_path, case):
    fields, fragments = MAP_CASES[case]
    expect_error(write_map(tmp_path, **fields), *fragments)


def test_missing_image(tmp_path):
    path = write_map(tmp_path, image_file="ghost.pgm")
    (tmp_path / "ghost.pgm").unlink()
    expect_error(path, "image", "ghost.pgm", "does not exist")


@pytest.mark.parametrize(
    "content",
    [b"this is not an image at all",
     b"P5\n5 4\n255\n\x00\x01",  # a PGM header promising more pixels than follow
     b"",
     b"\x89PNG\r\n\x1a\n" + b"\x00" * 40],  # PNG signature, garbage chunks
    ids=["text", "truncated-pgm", "empty", "bad-png"],
)
def test_corrupt_image(tmp_path, content):
    (tmp_path / "map.pgm").write_bytes(content)
    expect_error(write_map(tmp_path), "image", "map.pgm", "unreadable")


def test_image_is_a_directory(tmp_path):
    (tmp_path / "map.pgm").mkdir()
    expect_error(write_map(tmp_path), "image", "map.pgm")


def test_sixteen_bit_image_is_rejected(tmp_path):
    Image.fromarray(np.full((3, 3), 60000, dtype=np.uint16)).save(tmp_path / "deep.png")
    expect_error(write_map(tmp_path, image_file="deep.png"), "image", "8-bit")


@pytest.mark.parametrize("value", [0, 100, 205], ids=["occupied", "unknown", "unknown-205"])
def test_map_with_no_free_cell(tmp_path, value):
    expect_error(write_map(tmp_path, np.full((6, 7), value, dtype=np.uint8)), "no free cell", "free_thresh")


@pytest.mark.parametrize(
    ("text", "line", "key"),
    [
        ("name: d\nwidth: 2.0\nheight: 1.0\nobstacles:\n  - rectangle: [0.1, 0.1, 0.2, 0.2]\n"
         "obstacles:\n  - circle: {center: [1.0, 0.5], radius: 0.1}\n", 6, "obstacles"),
        ("name: d\nwidth: 2.0\nheight: 1.0\nobstacles:\n  - circle: {center: [1.0, 0.5], radius: 0.1, radius: 0.2}\n",
         5, "radius"),
    ],
    ids=["second-obstacles-list", "radius-twice"],
)
def test_duplicate_keys_are_rejected(tmp_path, text, line, key):
    """PyYAML keeps the last of two equal keys; a second obstacles list must not drop the first."""
    path = tmp_path / "dup.yaml"
    path.write_text(text, encoding="utf-8")
    expect_error(path, f"line {line}", "duplicate key", repr(key))


def test_yaml_merge_keys_are_not_duplicates(tmp_path):
    path = tmp_path / "merge.yaml"
    path.write_text("name: d\nwidth: 2.0\nheight: 1.0\nobstacles:\n"
                    "  - circle: &c {center: [1.0, 0.5], radius: 0.1}\n"
                    "  - circle: {<<: *c, center: [0.5, 0.5]}\n", encoding="utf-8")
    dom = load_domain(path)
    assert [o.to_dict() for o in dom.obstacles] == [
        {"circle": {"center": [1.0, 0.5], "radius": 0.1}}, {"circle": {"center": [0.5, 0.5], "radius": 0.1}}]
