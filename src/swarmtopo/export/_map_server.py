"""ROS map_server maps of a build: ``p_free`` in ``mode: scale`` and the three-state map in ``trinary``.

map_server's conventions (``nav2_map_server`` ``map_io``, the same as ROS 1 ``map_server``):

- image row 0 is the *top* of the map (the largest y); swarmtopo's arrays have row 0 at the
  lowest y, so they are flipped;
- ``origin`` is the pose ``[x, y, yaw]`` of the lower-left pixel's lower-left corner (yaw 0);
- with ``negate: 0`` a pixel value ``v`` is read as the occupancy ``p = (255 - v) / 255``; a pixel is
  occupied when ``p > occupied_thresh``, free when ``p < free_thresh`` and unknown otherwise
  (``trinary``); ``scale`` keeps the values in between as costs.

The trinary image uses map_saver's values: 254 free (``p = 0.004``), 0 occupied (``p = 1``) and
205 unknown (``p = 0.196``, just above ``free_thresh = 0.196``, ROS map_saver's threshold).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from .._io import atomic_write
from .._validate import check_array
from ..errors import ParameterError
from ..grid import Grid
from ..outputs import STATE_FREE, STATE_OBSTACLE, STATE_UNKNOWN

__all__ = ["FREE_VALUE", "OCCUPIED_VALUE", "UNKNOWN_VALUE", "TRINARY_THRESHOLDS", "SCALE_THRESHOLDS",
           "scale_image", "trinary_image", "map_yaml", "write_pgm", "write_map_server", "write_text"]

#: map_saver's pixel values of the trinary image.
FREE_VALUE, OCCUPIED_VALUE, UNKNOWN_VALUE = 254, 0, 205
#: ``(free_thresh, occupied_thresh)`` of the trinary map: 205 reads as unknown, 254 as free, 0 as occupied.
TRINARY_THRESHOLDS = (0.196, 0.65)
#: ``(free_thresh, occupied_thresh)`` of the scale map (Nav2's defaults): free where ``p_free > 0.75``.
SCALE_THRESHOLDS = (0.25, 0.65)


def scale_image(p_free: np.ndarray) -> np.ndarray:
    """The ``mode: scale`` image of a free-probability map (top row first).

    Parameters
    ----------
    p_free : (ny, nx) ndarray of float
        Probability that each cell is free, in [0, 1]; row 0 is the lowest y.

    Returns
    -------
    (ny, nx) ndarray of uint8
        ``round(255 * p_free)`` flipped so that row 0 is the top: map_server reads the occupancy
        ``(255 - v) / 255 = 1 - p_free`` (to 1/510).

    Examples
    --------
    >>> scale_image(np.array([[0.0, 1.0], [0.5, 0.25]])).tolist()
    [[128, 64], [0, 255]]
    """
    p = check_array(p_free, "p_free", ndim=2, dtype=np.float64, finite=True)
    img: np.ndarray = np.rint(np.clip(p, 0.0, 1.0) * 255.0).astype(np.uint8)[::-1]
    return np.ascontiguousarray(img)


def trinary_image(state: np.ndarray) -> np.ndarray:
    """The ``mode: trinary`` image of a three-state map (top row first).

    Parameters
    ----------
    state : (ny, nx) ndarray of int
        0 free, 1 obstacle, 2 unknown (``swarmtopo.outputs.STATE_*``); row 0 is the lowest y.

    Returns
    -------
    (ny, nx) ndarray of uint8
        :data:`FREE_VALUE`, :data:`OCCUPIED_VALUE` and :data:`UNKNOWN_VALUE`, row 0 the top.

    Examples
    --------
    >>> trinary_image(np.array([[0, 1], [2, 0]])).tolist()
    [[205, 254], [254, 0]]
    """
    s = check_array(state, "state", ndim=2)
    img = np.full(s.shape, FREE_VALUE, dtype=np.uint8)
    img[s == STATE_OBSTACLE] = OCCUPIED_VALUE
    img[s == STATE_UNKNOWN] = UNKNOWN_VALUE
    bad = ~np.isin(s, (STATE_FREE, STATE_OBSTACLE, STATE_UNKNOWN))
    if bad.any():
        raise ParameterError(f"state: expected values 0, 1 or 2, got {s[bad].flat[0]!r}")
    return np.ascontiguousarray(img[::-1])


def map_yaml(image: str, grid: Grid, *, mode: str, thresholds: tuple[float, float]) -> dict[str, Any]:
    """The map_server YAML mapping of an image of `grid` (origin: the lower-left pixel, yaw 0).

    Examples
    --------
    >>> map_yaml("m.pgm", Grid(0.05, (1.0, 2.0), (3, 4)), mode="trinary", thresholds=(0.196, 0.65))["origin"]
    [1.0, 2.0, 0.0]
    """
    free_thresh, occupied_thresh = thresholds
    return {"image": image, "mode": mode, "resolution": float(grid.resolution),
            "origin": [float(grid.origin[0]), float(grid.origin[1]), 0.0], "negate": 0,
            "occupied_thresh": float(occupied_thresh), "free_thresh": float(free_thresh)}


def _pgm_writer(image: np.ndarray) -> Callable[[IO[Any]], None]:
    """Binary PGM (P5, maxval 255) of an (H, W) uint8 image, row 0 first."""
    h, w = image.shape

    def write(fh: IO[Any]) -> None:
        fh.write(f"P5\n# swarmtopo\n{w} {h}\n255\n".encode("ascii"))
        fh.write(np.ascontiguousarray(image, dtype=np.uint8).tobytes())

    return write


def write_pgm(path: str | Path, image: np.ndarray) -> Path:
    """Write an (H, W) uint8 image as a binary PGM (row 0 is the top), atomically."""
    return atomic_write(path, _pgm_writer(np.asarray(image, dtype=np.uint8)), binary=True)


def write_text(path: str | Path, text: str) -> Path:
    """Write `text` to `path` atomically."""

    def write(fh: IO[Any]) -> None:
        fh.write(text)

    return atomic_write(path, write)


def _write_yaml(path: Path, data: dict[str, Any]) -> Path:
    return write_text(path, yaml.safe_dump(data, sort_keys=False, default_flow_style=None))


def write_map_server(dest: str | Path, *, p_free: np.ndarray, state: np.ndarray, grid: Grid) -> list[Path]:
    """Write ``p_free.pgm``/``p_free.yaml`` (``mode: scale``) and ``map.pgm``/``map.yaml`` (``trinary``).

    Parameters
    ----------
    dest : str or Path
        Folder to write into (created).
    p_free : (ny, nx) ndarray of float64
        Probability of free space, row 0 the lowest y.
    state : (ny, nx) ndarray of int8
        The three-state map: 0 free, 1 obstacle, 2 unknown.
    grid : Grid
        Resolution and origin (the lower-left corner of cell ``(0, 0)``) of both maps.

    Returns
    -------
    list of Path
        The four files, each written atomically.
    """
    out = Path(dest)
    out.mkdir(parents=True, exist_ok=True)
    return [
        write_pgm(out / "p_free.pgm", scale_image(p_free)),
        _write_yaml(out / "p_free.yaml", map_yaml("p_free.pgm", grid, mode="scale", thresholds=SCALE_THRESHOLDS)),
        write_pgm(out / "map.pgm", trinary_image(state)),
        _write_yaml(out / "map.yaml", map_yaml("map.pgm", grid, mode="trinary", thresholds=TRINARY_THRESHOLDS)),
    ]
