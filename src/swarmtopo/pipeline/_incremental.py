"""The incremental map (paper Table I): records in any batches, a batch build's map on demand.

The Eq. 2 score is a sum over records, and the evidence build keeps it as one tile per group of
robots (:func:`~swarmtopo.probability.robot_score_tiles`). :class:`IncrementalMap` keeps those
tiles up to date as records arrive, so that adding records costs O(new records x support), and
reruns the rest of the build (coverage, persistent homology, bootstrap, segmentation, verdict,
AGVD) only in :meth:`IncrementalMap.snapshot`, and only when the score changed.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..domain import Domain, domain_grid
from ..errors import ParameterError
from ..grid import Grid
from ..logs import RobotLog
from ..probability import ScoreTiles, path_segments
from ..probability._records import prepare_records
from ._build import build_stages
from ._incoming import Records, records_log
from ._outside import check_outside
from ._params import BuildParams
from ._result import MapResult
from ._tilestack import TileStack

__all__ = ["GROUPS", "IncrementalMap", "build_from_tiles"]

#: The largest number of robot groups (tiles), as :func:`~swarmtopo.probability.robot_score_tiles`.
GROUPS = 64


@dataclass
class _Robot:
    """The records of one robot (chunks in arrival order) and the key of its last accumulated record."""

    chunks: list[tuple[np.ndarray, ...]] = field(default_factory=list)
    seqs: set[int] = field(default_factory=set)
    last: tuple[float, int] = (-np.inf, -1)
    n: int = 0
    sorted_cache: tuple[np.ndarray, ...] | None = None
    tail: tuple[float, np.ndarray, np.ndarray] | None = None  # (t, mean, cov) of the record keyed `last`

    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t, seq, mean, cov)`` of all its records, sorted by time then sequence number."""
        if self.sorted_cache is None or self.sorted_cache[0].shape[0] != self.n:
            t, seq, mean, cov = (np.concatenate([c[i] for c in self.chunks]) for i in range(4))
            order = np.lexsort((seq, t))
            self.sorted_cache = (t[order], seq[order], mean[order], cov[order])
            self.chunks = [self.sorted_cache]
        t, seq, mean, cov = self.sorted_cache
        return t, seq, mean, cov


def _appended_segments(before: tuple[float, np.ndarray, np.ndarray] | None, t: np.ndarray, mean: np.ndarray,
                       cov: np.ndarray, robot: int, max_gap_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The path-segment records of a robot's new records (time order) that follow `before`, its
    last record so far (None: it has none), as :func:`~swarmtopo.probability.path_segments` of
    the robot's whole log gives them."""
    if before is not None:
        t = np.r_[before[0], t]
        mean = np.concatenate([before[1][None], mean])
        cov = np.concatenate([before[2][None], cov])
    seg = path_segments(mean, cov, np.full(t.shape[0], robot, dtype=np.int64), t, max_gap_s=max_gap_s)
    skip = 0 if before is None else 1
    return seg.mean[skip:], seg.cov[skip:]


def build_from_tiles(log: RobotLog, domain: Domain, grid: Grid, params: BuildParams, tiles: ScoreTiles, *,
                     tiles_s: float = 0.0, clipped: tuple[str, ...] = ()) -> MapResult:
    """The rest of a build, given the score tiles of `log`'s records on `grid` (:func:`~swarmtopo.pipeline._build.build_stages`)."""
    return build_stages(log, domain, grid, params, tiles=tiles, tiles_s=tiles_s, clipped=clipped)


def _deal(robots: Sequence[int]) -> dict[int, tuple[int, ...]]:
    """Each robot's group, as :func:`~swarmtopo.probability.robot_score_tiles` deals them: the robot
    with the ``j``-th smallest id goes to group ``j mod G``, ``G = min(n_robots, GROUPS)``; a group
    is named by its robots in increasing id order (the order its tile accumulates them)."""
    ids = sorted(robots)
    G = min(len(ids), GROUPS)
    groups = [tuple(ids[g::G]) for g in range(G)]
    return {r: m for m in groups for r in m}


class IncrementalMap:
    """A map that takes records in any batches and gives a batch build's :class:`MapResult` on demand.

    Parameters
    ----------
    domain : Domain
        The known domain; its rasterisation at ``params.resolution`` is the map's grid.
    params : BuildParams, optional
        As for :func:`~swarmtopo.pipeline.build_map` (default ``BuildParams()``).
    metadata : dict, optional
        The log metadata that :meth:`snapshot` reports (and whose ``parameters.duration``, if any,
        the verdict's advice uses), as a batch log would carry it.
    clip_outside : bool, optional
        As for :func:`~swarmtopo.pipeline.build_map`: by default a batch with estimates far outside
        the domain is refused (nothing of it is added); True keeps them, and snapshots carry the
        warning line.

    Notes
    -----
    *What a snapshot equals.* :meth:`snapshot` returns the :class:`MapResult` of
    ``build_map(log, domain, params)`` where ``log`` holds every record added (and not removed),
    sorted by robot, then time, then sequence number (the order :func:`~swarmtopo.logs.read_log`
    keeps for a file written in that order; :meth:`log` returns it). With ``score="evidence"``
    (default) every map is bitwise the batch build's, timings aside. With ``score="paper"`` the
    score is the sum of the group tiles instead of one running sum, equal to about 1e-15 relative.

    *Cost of an update.* The score is kept as the batch build's tiles, one per robot group (a
    robot per tile up to 64 robots). A tile adds its records in the batch order, so a record is
    added to its tile at once, O(support), when it comes after every record of its tile in that
    order (the usual case: each robot's records arrive in time order, up to 64 robots). Otherwise
    (a record older than its robot's last one, or, beyond 64 robots, a record of a robot that is
    not the last of its group, or a new robot that changes the deal), the tile is marked and
    re-accumulated from the stored records at the next :meth:`snapshot`, O(records of the group),
    which keeps the result bitwise. With the segment kernel (the evidence score's default) a
    record's kernel is the path segment from its robot's previous record
    (:func:`~swarmtopo.probability.path_segments`), so a record that comes last adds that one
    kernel, and a re-accumulated group takes the segments of its stored records: bitwise too.

    *What reruns.* Persistent homology, the bootstrap, the segmentation, the verdict and the AGVD
    rerun in :meth:`snapshot`, and only when records changed since the last one (otherwise the
    same object is returned). The confidence (the bootstrap over robot groups) is recomputed, not
    updated: each resample is a weighted sum of the tiles followed by its own persistent homology,
    and any new record changes a tile and so every resample. The coverage map is recomputed too,
    not updated: it depends on the median record uncertainty and the median step between
    consecutive records, global statistics that any record can move, and it costs
    O(K log K + cells) (milliseconds at 200^2 cells), far below the score. True positions are not
    kept.

    Not thread-safe: callers that share one map between threads hold a lock.

    Examples
    --------
    >>> from swarmtopo.domain import load_domain
    >>> inc = IncrementalMap(load_domain("square-1"), BuildParams(resolution=0.1))
    >>> inc.add({"robot": [0, 0], "t": [0.0, 1.0], "x": [0.5, 0.6], "y": [0.5, 0.5],
    ...          "var_x": [1e-3, 1e-3], "cov_xy": [0.0, 0.0], "var_y": [1e-3, 1e-3], "seq": [0, 1]})
    2
    >>> inc.add({"robot": [0], "t": [1.0], "x": [0.6], "y": [0.5], "var_x": [1e-3], "cov_xy": [0.0],
    ...          "var_y": [1e-3], "seq": [1]})  # a resent record adds nothing
    0
    >>> len(inc), inc.robots
    (2, (0,))
    """

    def __init__(self, domain: Domain, params: BuildParams | None = None, *,
                 metadata: Mapping[str, Any] | None = None, clip_outside: bool = False) -> None:
        self.domain = domain
        self.params = BuildParams() if params is None else params
        self.grid = domain_grid(domain, self.params.resolution)
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.clip_outside = bool(clip_outside)
        self._robots: dict[int, _Robot] = {}
        self._group: dict[int, tuple[int, ...]] = {}
        self._tiles = TileStack(self.grid.shape)
        self._dirty: set[tuple[int, ...]] = set()
        self._cache: MapResult | None = None
        self._n_auto = 0

    def __len__(self) -> int:
        return sum(r.n for r in self._robots.values())

    @property
    def robots(self) -> tuple[int, ...]:
        """The robot ids with records, increasing."""
        return tuple(sorted(self._robots))

    def records_per_robot(self) -> dict[int, int]:
        """``{robot id: number of records}``."""
        return {r: self._robots[r].n for r in self.robots}

    @property
    def changed(self) -> bool:
        """Whether records changed since the last :meth:`snapshot`."""
        return self._cache is None

    def validate(self, records: Records, *, source: str = "records", locate: Any = None,
                 seq_start: int = 0) -> tuple[RobotLog, np.ndarray]:
        """Check a batch as :meth:`add` does, without adding it: the log reader's rules, the
        outside-domain gate of :func:`~swarmtopo.pipeline.build_map` and the probability stage's
        checks. Returns the batch as a sorted log and its sequence numbers; reads no mutable state
        (safe from any thread).

        Raises
        ------
        LogFormatError, ParameterError
            As :meth:`add`.
        """
        log, seq = records_log(records, source=source, locate=locate, seq_start=seq_start)
        check_outside(log, self.domain, clip_outside=self.clip_outside)  # the gate of build_map, per batch
        prob = self.params.probability
        prepare_records(log.mean, log.cov, self.grid, support_sigmas=prob.support_sigmas, truncate=prob.truncate)
        return log, seq

    def add(self, records: Records, *, source: str = "records", locate: Any = None) -> int:
        """Add a batch of records (any robots, any order); returns how many were new.

        Parameters
        ----------
        records : RobotLog, mapping of columns, or sequence of mappings
            The log columns and an optional ``seq``, a per-robot sequence number: a record whose
            ``(robot, seq)`` is already held is skipped (a resent batch adds nothing). Without
            ``seq``, records are numbered in arrival order and never skipped.
        source, locate : keyword-only
            For messages, as :func:`records_log`.

        Raises
        ------
        LogFormatError
            A record the log reader rejects (nothing of the batch is added).
        ParameterError
            Records the probability stage rejects (nothing of the batch is added).
        """
        log, seq = self.validate(records, source=source, locate=locate, seq_start=self._n_auto)
        self._n_auto += len(log)
        keep = self._new_records(log.robot, seq)
        if not keep.any():
            return 0
        idx = np.flatnonzero(keep)
        robot, t, s, mean, cov = log.robot[idx], log.t[idx], seq[idx], log.mean[idx], log.cov[idx]
        new_ids = set(np.unique(robot).tolist()) - set(self._robots)
        for r in new_ids:
            self._robots[r] = _Robot()
        if new_ids:
            self._redeal()
        starts = np.flatnonzero(np.r_[True, robot[1:] != robot[:-1]])
        prob = self.params.probability
        kernels: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for a, b in zip(starts, np.r_[starts[1:], robot.size], strict=True):
            r, i = int(robot[a]), np.arange(a, b)
            before = self._robots[r].tail
            if self._store(r, i, t, s, mean, cov):
                m_i, c_i = mean[i], cov[i]
                if self.params.kernel == "segment":  # the segments that lead to the new records
                    m_i, c_i = _appended_segments(before, t[i], m_i, c_i, r, prob.segment_max_gap_s)
                kernels.append((m_i, c_i, robot[i]))
        if kernels:  # every record that comes last in its tile: one kernel call for the whole batch
            m_k, c_k, r_k = (np.concatenate([k[j] for k in kernels]) for j in range(3))
            rec = prepare_records(m_k, c_k, self.grid, support_sigmas=prob.support_sigmas, truncate=prob.truncate)
            self._tiles.accumulate(rec, np.array([self._tiles.slot[self._group[int(q)]] for q in r_k]))
        self._cache = None
        return int(idx.size)

    def _new_records(self, robot: np.ndarray, seq: np.ndarray) -> np.ndarray:
        """(K,) bool: the records whose ``(robot, seq)`` is neither held nor earlier in the batch."""
        keep = np.ones(robot.size, dtype=bool)
        seen: set[tuple[int, int]] = set()
        for i, (r, s) in enumerate(zip(robot.tolist(), seq.tolist(), strict=True)):
            held = self._robots.get(r)
            if (r, s) in seen or (held is not None and s in held.seqs):
                keep[i] = False
            seen.add((r, s))
        return keep

    def _store(self, r: int, i: np.ndarray, t: np.ndarray, s: np.ndarray, mean: np.ndarray,
               cov: np.ndarray) -> bool:
        """Store robot `r`'s new records ``i`` (sorted); True when they come last in its tile (then
        the caller adds them to it), else the tile is marked for rebuilding."""
        rob = self._robots[r]
        first = (float(t[i[0]]), int(s[i[0]]))
        rob.chunks.append((t[i], s[i], mean[i], cov[i]))
        rob.seqs.update(s[i].tolist())
        rob.n += int(i.size)
        m = self._group[r]
        at_end = m not in self._dirty and m[-1] == r and first > rob.last
        if not at_end:
            self._dirty.add(m)
        key = (float(t[i[-1]]), int(s[i[-1]]))
        if key > rob.last:
            rob.last, rob.tail = key, (float(t[i[-1]]), mean[i[-1]], cov[i[-1]])
        return at_end

    def _redeal(self) -> None:
        """Deal the robots to groups again; groups whose robots changed are marked for rebuilding."""
        self._group = _deal(list(self._robots))
        groups = set(self._group.values())
        self._tiles.keep_only(groups)
        self._dirty = {m for m in self._dirty if m in groups}
        for m in groups - set(self._tiles.slot):
            self._tiles.add(m)  # zero: right as it is if none of its robots has records yet
            if any(self._robots[r].n for r in m):
                self._dirty.add(m)

    def remove_robot(self, robot: int) -> int:
        """Drop every record of `robot` (the score is a sum over records); returns how many.

        Up to 64 robots each robot has its own tile, which is dropped; beyond, the robots are
        dealt again and the groups that changed are re-accumulated at the next snapshot.

        Raises
        ------
        ParameterError
            If `robot` has no records.
        """
        if robot not in self._robots:
            raise ParameterError(f"robot: expected one of the robots with records {list(self.robots)}, got {robot!r}")
        n = self._robots.pop(robot).n
        self._redeal()
        self._cache = None
        return n

    def log(self) -> RobotLog:
        """Every record held, sorted by robot, time and sequence number, as a :class:`RobotLog`."""
        if not self._robots:
            raise ParameterError("records: expected at least one record, got none")
        cols = [self._robots[r].columns() for r in self.robots]
        robot = np.concatenate([np.full(c[0].shape[0], r, dtype=np.int64) for r, c in zip(self.robots, cols,
                                                                                           strict=True)])
        t, _, mean, cov = (np.concatenate([c[j] for c in cols]) for j in range(4))
        return RobotLog(robot, t, np.ascontiguousarray(mean), cov, None, dict(self.metadata))

    def _rebuild(self, m: tuple[int, ...]) -> None:
        """Accumulate group `m`'s tile from its stored records (or their path segments), in the
        batch order."""
        cols = [self._robots[r].columns() for r in m]
        mean = np.concatenate([c[2] for c in cols])
        cov = np.concatenate([c[3] for c in cols])
        prob = self.params.probability
        if self.params.kernel == "segment":
            robot = np.concatenate([np.full(c[0].shape[0], r, dtype=np.int64) for r, c in zip(m, cols, strict=True)])
            seg = path_segments(mean, cov, robot, np.concatenate([c[0] for c in cols]),
                                max_gap_s=prob.segment_max_gap_s)
            mean, cov = seg.mean, seg.cov
        rec = prepare_records(mean, cov, self.grid, support_sigmas=prob.support_sigmas, truncate=prob.truncate)
        self._tiles.rebuild(m, rec)
        for r, c in zip(m, cols, strict=True):
            self._robots[r].last = (float(c[0][-1]), int(c[1][-1]))
            self._robots[r].tail = (float(c[0][-1]), c[2][-1], c[3][-1])

    def score_tiles(self) -> ScoreTiles:
        """The :class:`~swarmtopo.probability.ScoreTiles` of the records held (a copy)."""
        for m in sorted(self._dirty):
            self._rebuild(m)
        self._dirty.clear()
        ids = self.robots
        G = min(len(ids), GROUPS)
        tiles = self._tiles.stacked([self._group[ids[g]] for g in range(G)])
        group_of_robot = np.arange(len(ids), dtype=np.int64) % G if G else np.zeros(0, dtype=np.int64)
        robots = np.asarray(ids, dtype=np.int64)
        for a in (tiles, group_of_robot, robots):
            a.flags.writeable = False
        return ScoreTiles(tiles=tiles, group_of_robot=group_of_robot, robots=robots)

    def snapshot(self) -> MapResult:
        """The map of every record held: :func:`~swarmtopo.pipeline.build_map` of :meth:`log`.

        Reruns the stages after the score only when records changed since the last call; otherwise
        returns the same object.

        Raises
        ------
        ParameterError
            If no record is held.
        """
        if self._cache is not None:
            return self._cache
        log = self.log()
        t0 = time.perf_counter()
        tiles = self.score_tiles()
        clipped = check_outside(log, self.domain, clip_outside=True) if self.clip_outside else ()
        self._cache = build_from_tiles(log, self.domain, self.grid, self.params, tiles,
                                       tiles_s=time.perf_counter() - t0, clipped=clipped)
        return self._cache
