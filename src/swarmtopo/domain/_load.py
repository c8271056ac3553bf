"""Loading and validating domains: shapes YAML files, ROS map_server maps and presets."""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import yaml

from .._gate import (
    MAX_COORDINATE,
    MAX_LOG_BYTES,
    MAX_YAML_BYTES,
    BudgetLoader,
    check_image,
    exists,
    load_yaml,
    open_regular,
    read_text,
)
from .._validate import _short_repr, check_number
from ..errors import DomainError
from ._model import Circle, Domain, Obstacle, Polygon, RasterMap, Rectangle

__all__ = ["load_domain", "list_presets", "preset_path", "parse_shapes", "parse_map_server"]

_SHAPES_KEYS = {"name", "width", "height", "obstacles"}
_SHAPES_REQUIRED = ("width", "height", "obstacles")
_MAP_SERVER_KEYS = {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"}
_MAP_SERVER_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
_MODES = ("trinary", "scale", "raw")


class _YamlLoader(BudgetLoader):
    """``yaml.SafeLoader`` that also reads YAML 1.2 floats such as ``5e-2``, ``1.5e2`` or ``1.e-3``.

    PyYAML implements YAML 1.1, whose floats need a dot and a signed exponent, so ``5e-2`` and
    ``1.5e2`` are strings there; ROS map_server (yaml-cpp, YAML 1.2) reads them as numbers, and so
    do we. Integers stay integers (the int resolver comes first).

    A key given twice in one mapping is an error (PyYAML would silently keep the last one, so a
    second ``obstacles:`` list would drop the first). Depth and alias-expanded size are bounded
    (:class:`~swarmtopo._gate.BudgetLoader`).
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:  # unhashable: the base class reports it
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark, f"found duplicate key {_short_repr(key)}",
                        key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


_YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|[0-9]+[eE][-+]?[0-9]+)$"),
    list("-+0123456789."),
)


def list_presets() -> dict[str, str]:
    """Built-in presets: ``{name: one-line description}``, sorted by name."""
    out = {}
    for entry in sorted(resources.files("swarmtopo").joinpath("presets").iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".yaml"):
            text = entry.read_text(encoding="utf-8")
            first = text.splitlines()[0] if text else ""
            out[entry.name[:-5]] = first.lstrip("# ").strip() if first.startswith("#") else ""
    return out


def preset_path(name: str) -> Path:
    """Path of the preset file called `name` (raises DomainError if there is none)."""
    entry = resources.files("swarmtopo").joinpath("presets", f"{name}.yaml")
    if not entry.is_file():
        raise DomainError(f"unknown preset {name!r}: expected one of {', '.join(list_presets())}")
    return Path(str(entry))


def load_domain(spec: str | Path) -> Domain:
    """Load a domain from a preset name, a shapes YAML file or a map_server YAML file.

    Parameters
    ----------
    spec : str or Path
        A preset name (see :func:`list_presets`) or the path of a YAML file. A file with an
        ``image`` key is read as a ROS map_server map, any other as a shapes domain.

    Returns
    -------
    Domain

    Raises
    ------
    DomainError
        For a missing or unreadable file, malformed YAML, unknown keys, missing fields,
        non-positive sizes, self-intersecting polygons, obstacles outside the domain, a missing
        or unreadable image, or a map with no free cell. The message names the file and field.
    """
    text_spec = str(spec)
    path = Path(text_spec)
    if not path.suffix and not exists(path) and "/" not in text_spec:
        p = preset_path(text_spec)
        domain = _load_file(p)
        return Domain(domain.name, domain.width, domain.height, domain.origin, domain.obstacles,
                      domain.raster, f"preset:{text_spec}")
    return _load_file(path)


def _load_file(path: Path) -> Domain:
    if not exists(path):
        presets = ", ".join(list_presets())
        raise DomainError(f"{_short_repr(str(path), 300)[1:-1]}: no such file (and not a preset name; presets are: "
                          f"{presets})")
    text = read_text(path, limit=MAX_YAML_BYTES, what="domain file", error=DomainError)
    data = load_yaml(text, path=path, loader=_YamlLoader, error=DomainError)
    if not isinstance(data, dict):
        raise DomainError(f"{path}: expected a YAML mapping at the top level, got {type(data).__name__}")
    if "image" in data:
        return parse_map_server(data, path)
    return parse_shapes(data, path)


# --------------------------------------------------------------------------- shapes format


def _point(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise DomainError(f"{where}: expected a point [x, y], got {_short_repr(value)}")
    return (_coordinate(value[0], f"{where}[0]"), _coordinate(value[1], f"{where}[1]"))


def _coordinate(value: Any, where: str) -> float:
    """A coordinate in metres: finite and within :data:`~swarmtopo._gate.MAX_COORDINATE` of 0."""
    v = check_number(value, where, error=DomainError)
    if abs(v) > MAX_COORDINATE:
        raise DomainError(f"{where}: expected a coordinate within {MAX_COORDINATE:g} m of 0, got {v:g}")
    return v


def _length(value: Any, where: str) -> float:
    """A positive length in metres, at most :data:`~swarmtopo._gate.MAX_COORDINATE`."""
    v = check_number(value, where, low=0.0, low_open=True, error=DomainError)
    if v > MAX_COORDINATE:
        raise DomainError(f"{where}: expected a positive number of metres at most {MAX_COORDINATE:g}, got {v:g}")
    return v


def _check_keys(data: dict[Any, Any], allowed: set[str], required: tuple[str, ...], where: str) -> None:
    unknown = sorted(set(map(str, data)) - allowed)
    if unknown:
        shown = ", ".join(_short_repr(k) for k in unknown[:5]) + (f" and {len(unknown) - 5} more" if len(unknown) > 5 else "")
        raise DomainError(f"{where}: unknown key(s) {shown}; allowed: {', '.join(sorted(allowed))}")
    missing = [k for k in required if k not in data]
    if missing:
        raise DomainError(f"{where}: missing required field(s) {', '.join(map(repr, missing))}")


def _obstacle(item: Any, where: str) -> Obstacle:
    if not isinstance(item, dict) or len(item) != 1:
        raise DomainError(f"{where}: expected a mapping with exactly one of 'rectangle', 'circle', 'polygon', got {_short_repr(item)}")
    (kind, value), = item.items()
    if kind == "rectangle":
        if not isinstance(value, (list, tuple)) or len(value) != 4:
            raise DomainError(f"{where}.rectangle: expected [xmin, ymin, xmax, ymax], got {_short_repr(value)}")
        xmin, ymin, xmax, ymax = (_coordinate(v, f"{where}.rectangle[{i}]") for i, v in enumerate(value))
        if xmax <= xmin or ymax <= ymin:
            raise DomainError(f"{where}.rectangle: expected xmin < xmax and ymin < ymax (a positive size), got {_short_repr(list(value))}")
        return Rectangle(xmin, ymin, xmax, ymax)
    if kind == "circle":
        if not isinstance(value, dict):
            raise DomainError(f"{where}.circle: expected {{center: [x, y], radius: r}}, got {_short_repr(value)}")
        _check_keys(value, {"center", "radius"}, ("center", "radius"), f"{where}.circle")
        cx, cy = _point(value["center"], f"{where}.circle.center")
        return Circle(cx, cy, _length(value["radius"], f"{where}.circle.radius"))
    if kind == "polygon":
        if not isinstance(value, (list, tuple)) or len(value) < 3:
            raise DomainError(f"{where}.polygon: expected a list of at least 3 vertices [[x, y], ...], got {_short_repr(value)}")
        vertices = tuple(_point(v, f"{where}.polygon[{i}]") for i, v in enumerate(value))
        poly = Polygon(vertices)
        geom = poly.geometry
        if not geom.is_valid:
            reason = shapely.is_valid_reason(geom)
            raise DomainError(f"{where}.polygon: expected a simple polygon, but it is self-intersecting or degenerate ({reason})")
        if geom.area <= 0:
            raise DomainError(f"{where}.polygon: expected a polygon of positive area, got area {geom.area}")
        return poly
    raise DomainError(f"{where}: unknown obstacle type {_short_repr(kind)}; expected 'rectangle', 'circle' or 'polygon'")


def parse_shapes(data: dict[Any, Any], path: Path | str = "<domain>") -> Domain:
    """Build a :class:`Domain` from the parsed YAML mapping of a shapes file."""
    _check_keys(data, _SHAPES_KEYS, _SHAPES_REQUIRED, f"{path}")
    width = _length(data["width"], f"{path}: width")
    height = _length(data["height"], f"{path}: height")
    name = data.get("name", Path(str(path)).stem)
    if not isinstance(name, str) or not name:
        raise DomainError(f"{path}: name: expected a non-empty string, got {_short_repr(name)}")
    items = data["obstacles"] if data["obstacles"] is not None else []
    if not isinstance(items, list):
        raise DomainError(f"{path}: obstacles: expected a list, got {type(items).__name__}")
    obstacles = tuple(_obstacle(item, f"{path}: obstacles[{i}]") for i, item in enumerate(items))
    box = shapely.box(0.0, 0.0, width, height)
    for i, obstacle in enumerate(obstacles):
        outside = _outside(obstacle, width, height) if not isinstance(obstacle, Polygon) else not box.covers(obstacle.geometry)
        if outside:
            raise DomainError(
                f"{path}: obstacles[{i}] ({obstacle.kind}) extends outside the domain [0, {width:g}] x [0, {height:g}]"
            )
    return Domain(name, width, height, (0.0, 0.0), obstacles, None, str(path))


def _outside(obstacle: Rectangle | Circle, width: float, height: float) -> bool:
    if isinstance(obstacle, Rectangle):
        return obstacle.xmin < 0 or obstacle.ymin < 0 or obstacle.xmax > width or obstacle.ymax > height
    r = obstacle.radius
    return obstacle.cx - r < 0 or obstacle.cy - r < 0 or obstacle.cx + r > width or obstacle.cy + r > height


# --------------------------------------------------------------------------- map_server format


def parse_map_server(data: dict[Any, Any], path: Path | str) -> Domain:
    """Build a :class:`Domain` from a ROS map_server YAML mapping (``image`` relative to `path`).

    map_server conventions are followed exactly: image row 0 is the top of the map; ``origin``
    is the pose of the lower-left pixel (the yaw must be 0); with ``negate: 0`` the occupancy
    is ``p = (255 - value) / 255`` (``value / 255`` with ``negate: 1``); a pixel is occupied when
    ``p > occupied_thresh`` and free when ``p < free_thresh`` (strict), unknown otherwise. In
    ``raw`` mode the pixel value itself is the occupancy in percent. Colour images are averaged
    over their colour channels, and a fully transparent pixel is unknown. Occupied and unknown
    pixels are obstacles; the domain is the bounding box of the free pixels.
    """
    path = Path(path)
    _check_keys(data, _MAP_SERVER_KEYS, _MAP_SERVER_REQUIRED, f"{path}")
    resolution = _length(data["resolution"], f"{path}: resolution")
    origin = data["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3):
        raise DomainError(f"{path}: origin: expected [x, y, yaw], got {_short_repr(origin)}")
    ox = _coordinate(origin[0], f"{path}: origin[0]")
    oy = _coordinate(origin[1], f"{path}: origin[1]")
    yaw = check_number(origin[2], f"{path}: origin[2]", error=DomainError) if len(origin) == 3 else 0.0
    if yaw != 0.0:
        raise DomainError(f"{path}: origin[2]: a rotated map (yaw {yaw}) is not supported; expected yaw 0")
    negate = data["negate"]
    if isinstance(negate, bool) or not isinstance(negate, int) or negate not in (0, 1):  # yes/true are not 1
        raise DomainError(f"{path}: negate: expected 0 or 1, got {_short_repr(negate)}")
    occ = check_number(data["occupied_thresh"], f"{path}: occupied_thresh", error=DomainError)
    free_t = check_number(data["free_thresh"], f"{path}: free_thresh", error=DomainError)
    if not (0.0 <= free_t <= occ <= 1.0):
        raise DomainError(f"{path}: expected 0 <= free_thresh <= occupied_thresh <= 1, got free_thresh={free_t}, occupied_thresh={occ}")
    mode = data.get("mode", "trinary")
    if mode not in _MODES:
        raise DomainError(f"{path}: mode: expected one of {', '.join(_MODES)}, got {_short_repr(mode)}")
    image = data["image"]
    if not isinstance(image, str) or not image:
        raise DomainError(f"{path}: image: expected a file name, got {_short_repr(image)}")
    image_path = Path(image) if Path(image).is_absolute() else path.parent / image
    free_top_down = _read_free_pixels(image_path, negate=int(negate), free_thresh=free_t, mode=mode, yaml_path=path)
    free = np.ascontiguousarray(free_top_down[::-1])  # row 0 = lowest y
    if not free.any():
        raise DomainError(f"{path}: the map has no free cell (no pixel with occupancy < free_thresh={free_t})")
    rows = np.nonzero(free.any(axis=1))[0]
    cols = np.nonzero(free.any(axis=0))[0]
    x0 = ox + cols[0] * resolution
    y0 = oy + rows[0] * resolution
    width = (cols[-1] - cols[0] + 1) * resolution
    height = (rows[-1] - rows[0] + 1) * resolution
    if max(abs(ox), abs(oy)) + max(free.shape) * resolution > MAX_COORDINATE:
        raise DomainError(f"{path}: resolution, origin: expected a map within {MAX_COORDINATE:g} m of the origin, got "
                          f"{free.shape[1]} x {free.shape[0]} pixels of {resolution:g} m at ({ox:g}, {oy:g})")
    raster = RasterMap(free, resolution, (ox, oy))
    return Domain(path.stem, float(width), float(height), (float(x0), float(y0)), (), raster, str(path))


def _read_free_pixels(image_path: Path, *, negate: int, free_thresh: float, mode: str, yaml_path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError  # PIL is needed for map_server images only

    if not exists(image_path):
        raise DomainError(f"{yaml_path}: image: file {_short_repr(str(image_path), 300)} does not exist")
    where = f"{yaml_path}: image {_short_repr(str(image_path), 300)}"
    try:
        fh = open_regular(image_path, limit=MAX_LOG_BYTES, what="map image", error=DomainError)
    except DomainError as err:
        raise DomainError(f"{yaml_path}: image: {err}") from None
    try:
        with fh, check_image(fh, where=where, error=DomainError) as opened:
            opened.load()
            img: Image.Image = opened
            if img.mode in ("I;16", "I;16B", "I", "F"):
                raise DomainError(f"{yaml_path}: image {str(image_path)!r}: expected an 8-bit image, got mode {img.mode}")
            if img.mode in ("P", "PA"):  # palette: transparency may come from the palette
                img = img.convert("RGBA" if img.mode == "PA" or "transparency" in img.info else "RGB")
            elif img.mode not in ("L", "LA", "RGB", "RGBA"):  # e.g. "1" (bilevel PBM/PNG)
                img = img.convert("LA" if "A" in img.getbands() else "L")
            bands = img.getbands()
            alpha = np.asarray(img.getchannel("A")) if "A" in bands else None
            colour = [b for b in bands if b in ("R", "G", "B", "L")]
            arr = np.stack([np.asarray(img.getchannel(b), dtype=np.float64) for b in colour], axis=-1)
    except DomainError:
        raise
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError) as err:  # PIL: SyntaxError for a broken PNG
        raise DomainError(f"{where} is unreadable: {' '.join(str(err).split())[:200]}") from err
    value = arr.mean(axis=-1)
    if mode == "raw":
        p = value / 100.0
    else:
        p = value / 255.0 if negate else (255.0 - value) / 255.0
    free: np.ndarray = p < free_thresh
    if alpha is not None:
        free &= alpha > 0
    return free
