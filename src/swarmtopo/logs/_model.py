"""The robot log and the validation every format shares (columns -> a checked, sorted log)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._gate import MAX_COORDINATE
from ..errors import LogFormatError

__all__ = ["RobotLog", "REQUIRED_COLUMNS", "TRUE_COLUMNS", "Locate", "from_columns"]

REQUIRED_COLUMNS = ("robot", "t", "x", "y", "var_x", "cov_xy", "var_y")
TRUE_COLUMNS = ("true_x", "true_y")
_PSD_RTOL = 1e-9
#: Physical ranges: positions within MAX_COORDINATE m of 0, variances at most its square, times
#: within 1e12 s (ids below 2**53 when given as floats, which hold no larger integer exactly).
_RANGES = {"x": MAX_COORDINATE, "y": MAX_COORDINATE, "true_x": MAX_COORDINATE, "true_y": MAX_COORDINATE,
           "var_x": MAX_COORDINATE**2, "var_y": MAX_COORDINATE**2, "cov_xy": MAX_COORDINATE**2, "t": 1e12}
_EXACT_FLOAT_IDS = 2.0**53

#: Turns a record index into a location for messages: ``"line 17"``, ``"robot 2 record 5"``.
Locate = Callable[[int], str]


@dataclass(frozen=True, eq=False)
class RobotLog:
    """Validated robot records, sorted by robot then time.

    Attributes
    ----------
    robot : (K,) ndarray of int64
        Robot id of each record.
    t : (K,) ndarray of float64
        Record time, seconds.
    mean : (K, 2) ndarray of float64
        Estimated position ``(x, y)``, metres.
    cov : (K, 2, 2) ndarray of float64
        Covariance of the estimate, m^2 (symmetric positive semi-definite).
    true_pos : (K, 2) ndarray of float64 or None
        True position (simulation only), metres.
    metadata : dict
        JSON-serialisable provenance: domain, parameters, seed, version.
    """

    robot: np.ndarray
    t: np.ndarray
    mean: np.ndarray
    cov: np.ndarray
    true_pos: np.ndarray | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        k = len(self.t)
        shapes = {"robot": (k,), "mean": (k, 2), "cov": (k, 2, 2)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise LogFormatError(f"RobotLog.{name}: expected shape {shape}, got {np.shape(getattr(self, name))}")
        if self.true_pos is not None and np.shape(self.true_pos) != (k, 2):
            raise LogFormatError(f"RobotLog.true_pos: expected shape {(k, 2)}, got {np.shape(self.true_pos)}")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def n_robots(self) -> int:
        """Number of distinct robot ids."""
        return int(np.unique(self.robot).size)

    @property
    def has_truth(self) -> bool:
        """Whether the log carries true positions."""
        return self.true_pos is not None

    def columns(self) -> dict[str, np.ndarray]:
        """The log as named 1-D columns (the CSV/NPZ layout)."""
        cols = {
            "robot": self.robot,
            "t": self.t,
            "x": self.mean[:, 0],
            "y": self.mean[:, 1],
            "var_x": self.cov[:, 0, 0],
            "cov_xy": self.cov[:, 0, 1],
            "var_y": self.cov[:, 1, 1],
        }
        if self.true_pos is not None:
            cols["true_x"] = self.true_pos[:, 0]
            cols["true_y"] = self.true_pos[:, 1]
        return cols

    @classmethod
    def from_columns(cls, cols: Mapping[str, Any], *, metadata: Mapping[str, Any] | None = None,
                     source: str = "<log>", locate: Locate | None = None) -> RobotLog:
        """Validate named columns and build a sorted log.

        `locate(i)` turns a record index into a location string for messages (for a CSV file,
        ``"line 17"``); by default it is ``"robot R record N"``.
        """
        return from_columns(cols, metadata or {}, source, locate)

    def nees(self) -> float:
        """Mean normalised estimation error squared (2 dof) over records with an invertible covariance.

        Returns NaN when the log has no true positions or no such record.
        """
        if self.true_pos is None:
            return math.nan
        err = self.true_pos - self.mean
        det = self.cov[:, 0, 0] * self.cov[:, 1, 1] - self.cov[:, 0, 1] ** 2
        ok = det > 1e-30
        if not ok.any():
            return math.nan
        c = self.cov[ok]
        e = err[ok]
        inv00 = c[:, 1, 1] / det[ok]
        inv11 = c[:, 0, 0] / det[ok]
        inv01 = -c[:, 0, 1] / det[ok]
        q = inv00 * e[:, 0] ** 2 + 2 * inv01 * e[:, 0] * e[:, 1] + inv11 * e[:, 1] ** 2
        return float(q.mean())


def _default_locate(robot: np.ndarray) -> Locate:
    def locate(i: int) -> str:
        r = int(robot[i]) if np.isfinite(robot[i]) else robot[i]
        n = int(np.sum(robot[:i] == robot[i]))
        return f"robot {r} record {n}"

    return locate


def from_columns(cols: Mapping[str, Any], metadata: Mapping[str, Any], source: str,
                 locate: Locate | None) -> RobotLog:
    """Validate named columns (any format) and build the log sorted by robot, then file order.

    Raises
    ------
    LogFormatError
        Naming `source`, the record (through `locate`) and the rule broken.
    """
    names = _column_names(cols, source)
    arrays = _float_columns(cols, names, source)
    locate = locate or _default_locate(arrays["robot"])
    _check_values(arrays, names, source, locate)
    return _sorted_log(arrays, dict(metadata), source, locate)


def _column_names(cols: Mapping[str, Any], source: str) -> list[str]:
    """The columns to read: the required ones, plus both true-position columns when given."""
    missing = [c for c in REQUIRED_COLUMNS if c not in cols]
    if missing:
        raise LogFormatError(f"{source}: missing required column(s) {', '.join(missing)}; "
                             f"expected {','.join(REQUIRED_COLUMNS)}[,{','.join(TRUE_COLUMNS)}], got {','.join(cols)}")
    has_true = [c in cols for c in TRUE_COLUMNS]
    if any(has_true) and not all(has_true):
        raise LogFormatError(f"{source}: true_x and true_y must be given together, got only "
                             f"{[c for c in TRUE_COLUMNS if c in cols][0]}")
    return list(REQUIRED_COLUMNS) + (list(TRUE_COLUMNS) if all(has_true) else [])


def _float_columns(cols: Mapping[str, Any], names: list[str], source: str) -> dict[str, np.ndarray]:
    """Each column as a flat float64 array, all of one non-zero length."""
    arrays = {"robot": _robot_column(cols["robot"], source)}
    for name in names[1:]:
        try:
            arr = np.asarray(cols[name], dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as err:
            raise LogFormatError(f"{source}: column {name}: expected numbers: {err}") from err
        arrays[name] = arr
    k = len(arrays["t"])
    if k == 0:
        raise LogFormatError(f"{source}: empty log: expected at least one record")
    for name, arr in arrays.items():
        if len(arr) != k:
            raise LogFormatError(f"{source}: column {name} has {len(arr)} values, expected {k}")
    return arrays


def _robot_column(value: Any, source: str) -> np.ndarray:
    """The robot ids as a flat array: integers kept exactly (int64), floats only below 2**53."""
    try:
        arr = np.asarray(value).reshape(-1)
        if arr.dtype.kind == "u":
            if arr.size and int(arr.max()) >= 2**63:
                raise LogFormatError(f"{source}: column robot: expected ids that fit in int64, got {int(arr.max())}")
            return arr.astype(np.int64)
        if arr.dtype.kind == "i":
            return arr.astype(np.int64)
        arr = arr.astype(np.float64)
    except (TypeError, ValueError) as err:
        raise LogFormatError(f"{source}: column robot: expected numbers: {' '.join(str(err).split())[:120]}") from None
    big = np.isfinite(arr) & (np.abs(arr) >= _EXACT_FLOAT_IDS)
    if big.any():
        raise LogFormatError(f"{source}: column robot: expected integer ids (ids from 2**53 on are not exact as "
                             f"floats and would merge), got {arr[big][0]:.17g}")
    return arr


def _check_values(arrays: dict[str, np.ndarray], names: list[str], source: str, locate: Locate) -> None:
    """Finite values within physical ranges, integer robot ids, non-negative variances, PSD covariances."""
    for name in names:
        bad = ~np.isfinite(arrays[name])
        if bad.any():
            i = int(np.argmax(bad))
            raise LogFormatError(f"{source}: {locate(i)}: field {name}: expected a finite number, got {arrays[name][i]}")
    for name, most in _RANGES.items():
        if name in arrays:
            bad = np.abs(arrays[name]) > most
            if bad.any():
                i = int(np.argmax(bad))
                raise LogFormatError(f"{source}: {locate(i)}: field {name}: expected a value within {most:g} of 0 "
                                     f"(a physical range), got {float(arrays[name][i])!r}")
    robot = arrays["robot"]
    bad = (robot != np.round(robot)) | (robot < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise LogFormatError(f"{source}: {locate(i)}: field robot: expected a non-negative integer id, got {robot[i]}")
    vx, vy, cxy = arrays["var_x"], arrays["var_y"], arrays["cov_xy"]
    for name, var in (("var_x", vx), ("var_y", vy)):
        bad = var < 0
        if bad.any():
            i = int(np.argmax(bad))
            raise LogFormatError(f"{source}: {locate(i)}: field {name}: variance {var[i]} is negative; expected >= 0")
    det = vx * vy - cxy**2
    bad = det < -_PSD_RTOL * np.maximum(vx * vy, 1e-300)
    if bad.any():
        i = int(np.argmax(bad))
        raise LogFormatError(
            f"{source}: {locate(i)}: covariance [[{vx[i]}, {cxy[i]}], [{cxy[i]}, {vy[i]}]] is not positive "
            f"semi-definite: expected var_x*var_y - cov_xy^2 >= 0, got {det[i]:.3g}"
        )


def _sorted_log(arrays: dict[str, np.ndarray], metadata: dict[str, Any], source: str, locate: Locate) -> RobotLog:
    """The records sorted by robot (stable: file order within a robot); time must not go back."""
    robot_i = arrays["robot"].astype(np.int64)
    t = arrays["t"]
    k = len(t)
    if k < 2 or bool((robot_i[1:] >= robot_i[:-1]).all()):
        order = np.arange(k)  # already by robot: the stable sort below would give this order
    else:
        order = np.lexsort((np.arange(k), robot_i))  # stable by robot, keeping file order within a robot
    same = robot_i[order][1:] == robot_i[order][:-1]
    back = same & (t[order][1:] < t[order][:-1])
    if back.any():
        j = int(np.argmax(back))
        i_prev, i = int(order[j]), int(order[j + 1])
        raise LogFormatError(
            f"{source}: {locate(i)}: robot {robot_i[i]} time {t[i]} is before its previous record's "
            f"time {t[i_prev]} ({locate(i_prev)}); time must not go backwards within a robot"
        )
    mean = np.stack([arrays["x"], arrays["y"]], axis=1)[order]
    cov = np.empty((k, 2, 2))
    cov[:, 0, 0] = arrays["var_x"][order]
    cov[:, 1, 1] = arrays["var_y"][order]
    cov[:, 0, 1] = cov[:, 1, 0] = arrays["cov_xy"][order]
    true_pos = np.stack([arrays["true_x"], arrays["true_y"]], axis=1)[order] if "true_x" in arrays else None
    return RobotLog(robot_i[order], t[order].copy(), np.ascontiguousarray(mean), cov, true_pos, metadata)
