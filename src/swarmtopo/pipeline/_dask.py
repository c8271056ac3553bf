"""The probability map on Dask: records partitioned by robot group and time, each worker adding
its partitions into a running tile in place of a tree of tiles, the client adding the workers'
tiles; persistent homology and the AGVD stay local.

Dask and distributed are optional (extra ``dask``) and imported only when a cluster is used.
"""

from __future__ import annotations

import functools
import operator
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from .._validate import check_int
from ..domain import Domain, domain_grid
from ..errors import ParameterError
from ..grid import Grid
from ..logs import RobotLog
from ..probability import ScoreTiles
from ..probability._records import accumulate_score, prepare_records
from ._evidence import scored_log
from ._incremental import GROUPS, build_from_tiles
from ._outside import check_outside
from ._params import BuildParams
from ._result import MapResult

__all__ = ["DEFAULT_PARTITION_RECORDS", "DaskPlan", "chains", "dask_build_map", "dask_score_tiles", "open_client",
           "partition_records"]

#: Records per partition (one task, one tile) unless told otherwise.
DEFAULT_PARTITION_RECORDS = 200_000


@dataclass(frozen=True)
class DaskPlan:
    """How the records are cut: ``parts[j] = (group, start, stop)`` over the log's order (robot-major).

    Each group's records (its robots in increasing id order, each in time order, as
    :func:`~swarmtopo.probability.robot_score_tiles` accumulates them) are cut into consecutive
    runs of at most ``size`` records: partitions by robot group and time.
    """

    order: np.ndarray
    parts: tuple[tuple[int, int, int], ...]
    n_groups: int
    robots: np.ndarray
    group_of_robot: np.ndarray


def partition_records(log: RobotLog, *, size: int = DEFAULT_PARTITION_RECORDS, groups: int = GROUPS,
                      paper: bool = False) -> DaskPlan:
    """Cut `log`'s records into partitions of at most `size` records by robot group and time.

    With ``paper=True`` there is one group (the paper's score needs only the total).

    Examples
    --------
    >>> log = RobotLog(np.array([0, 0, 1, 1, 1]), np.arange(5.0), np.zeros((5, 2)), np.zeros((5, 2, 2)))
    >>> partition_records(log, size=2).parts
    ((0, 0, 2), (1, 2, 4), (1, 4, 5))
    """
    size = check_int(size, "size", low=1)
    robots, index = np.unique(log.robot, return_inverse=True)
    G = 1 if paper else min(int(robots.size), groups)
    group_of_robot = np.arange(robots.size, dtype=np.int64) % G
    group = group_of_robot[index.ravel()]
    order = np.argsort(group, kind="stable")  # by group, keeping the log's order (robot, then time) inside
    counts = np.bincount(group, minlength=G)
    bounds = np.concatenate(([0], np.cumsum(counts)))
    parts = tuple((g, int(a), int(min(a + size, bounds[g + 1])))
                  for g in range(G) for a in range(int(bounds[g]), int(bounds[g + 1]), size))
    return DaskPlan(order, parts, G, robots.astype(np.int64), group_of_robot)


def _accumulate_partition(tile: np.ndarray | None, mean: np.ndarray, cov: np.ndarray, grid: Grid,
                          support_sigmas: float, truncate: bool) -> np.ndarray:
    """A copy of `tile` (zeros when None) plus one partition's Eq. 2 terms, in record order (runs on a
    worker, one numba thread: a Dask worker thread is one core)."""
    rec = prepare_records(mean, cov, grid, support_sigmas=support_sigmas, truncate=truncate)
    out = np.zeros(grid.shape, dtype=np.float64) if tile is None else np.array(tile, dtype=np.float64, copy=True)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # thread-local in numba: this worker thread only
    try:
        accumulate_score(rec, np.arange(mean.shape[0]), out)
    finally:
        numba.set_num_threads(threads)
    return out


def chains(plan: DaskPlan, n_workers: int) -> list[tuple[int, int, tuple[tuple[int, int], ...]]]:
    """The accumulation chains: ``(worker, group, ((start, stop), ...))``, each a run of partitions
    summed in order into one tile on one worker.

    With several groups each group is one chain (its tile is then bitwise the local one) and the
    chains go to the workers by longest-first greedy balancing of their records. A single group
    (the paper's score) is cut into `n_workers` contiguous chains of nearly equal records, so
    that every worker has the same work; their tiles are added on the client.

    Examples
    --------
    >>> log = RobotLog(np.zeros(10, int), np.arange(10.0), np.zeros((10, 2)), np.zeros((10, 2, 2)))
    >>> chains(partition_records(log, size=3, paper=True), 2)
    [(0, 0, ((0, 3), (3, 5))), (1, 0, ((5, 8), (8, 10)))]
    """
    W = check_int(n_workers, "n_workers", low=1)
    size = max((b - a for _, a, b in plan.parts), default=1)
    if plan.n_groups == 1:
        total = max((b for _, _, b in plan.parts), default=0)
        cuts = np.linspace(0, total, W + 1).round().astype(np.int64)
        out = []
        for w in range(W):
            lo, hi = int(cuts[w]), int(cuts[w + 1])
            if hi > lo:
                out.append((w, 0, tuple((a, min(a + size, hi)) for a in range(lo, hi, size))))
        return out
    runs: dict[int, list[tuple[int, int]]] = {}
    for g, a, b in plan.parts:
        runs.setdefault(g, []).append((a, b))
    load = [0] * W
    out = []
    for g in sorted(runs, key=lambda g: (-sum(b - a for a, b in runs[g]), g)):
        w = int(np.argmin(load))
        load[w] += sum(b - a for a, b in runs[g])
        out.append((w, g, tuple(runs[g])))
    return sorted(out, key=lambda c: c[1])


def dask_score_tiles(log: RobotLog, grid: Grid, params: BuildParams, client: Any, *,
                     size: int = DEFAULT_PARTITION_RECORDS) -> ScoreTiles:
    """The score tiles of `log` computed on a Dask cluster (`client`: a ``distributed.Client``).

    Each chain of :func:`chains` runs on its own worker: the partitions' records are scattered to
    that worker, and each task adds one partition to the chain's running tile there, so no tile
    moves between workers; the client gathers one tile per chain. Equal to
    :func:`~swarmtopo.probability.robot_score_tiles`: bitwise for the evidence score (each group
    is summed in record order, as locally); to about 1e-15 relative for the paper's score (the
    workers' chains are added at the end). A worker holds at most two tiles per chain at a time.
    """
    prob = params.probability
    prepare_records(log.mean, log.cov, grid, support_sigmas=prob.support_sigmas, truncate=prob.truncate)  # checks
    plan = partition_records(log, size=size, paper=params.score == "paper")
    mean, cov = log.mean[plan.order], log.cov[plan.order]
    workers = sorted(client.scheduler_info()["workers"])
    if not workers:
        raise ParameterError("--dask: the cluster has no workers")
    plan_chains = chains(plan, len(workers))
    feeds: dict[int, Iterator[Any]] = {}  # one scatter per worker: its partitions' records, in chain order
    for w in range(len(workers)):
        arrays = [x for cw, _, runs in plan_chains if cw == w for a, b in runs for x in (mean[a:b], cov[a:b])]
        feeds[w] = iter(client.scatter(arrays, workers=[workers[w]], hash=False) if arrays else [])
    by_group: list[list[Any]] = [[] for _ in range(plan.n_groups)]
    for w, g, runs in plan_chains:
        where = [workers[w]]
        tile: Any = None
        for _ in runs:
            m, c = next(feeds[w]), next(feeds[w])
            tile = client.submit(_accumulate_partition, tile, m, c, grid, prob.support_sigmas, prob.truncate,
                                 workers=where, allow_other_workers=False, pure=False)
        by_group[g].append(tile)
    tiles = _collect(by_group, grid)
    group_of_robot = plan.group_of_robot if params.score != "paper" else np.zeros(plan.robots.size, dtype=np.int64)
    for arr in (tiles, group_of_robot, plan.robots):
        arr.flags.writeable = False
    return ScoreTiles(tiles=tiles, group_of_robot=group_of_robot, robots=plan.robots)


def _collect(by_group: list[list[Any]], grid: Grid) -> np.ndarray:
    """The (G, ny, nx) tiles: each chain's tile fetched as soon as it is done and released on its
    worker (so a worker keeps only its running tiles), a group's chains added in chain order (the
    result does not depend on which chain finishes first)."""
    import distributed  # optional dependency (extra "dask"), loaded only when a cluster is used

    where = {fut.key: (g, j) for g, futs in enumerate(by_group) for j, fut in enumerate(futs)}
    parts: list[list[np.ndarray | None]] = [[None] * len(futs) for futs in by_group]
    pending = [fut for futs in by_group for fut in futs]
    by_group.clear()  # the futures live only in `pending` and the iterator: a fetched tile is released
    for fut in distributed.as_completed(pending):  # type: ignore[no-untyped-call]
        g, j = where[fut.key]
        parts[g][j] = fut.result()
        fut.release()
    pending.clear()
    if not parts:
        return np.zeros((0, *grid.shape))
    return np.stack([functools.reduce(operator.add, [p for p in chain if p is not None]) for chain in parts])


def open_client(scheduler: str, *, n_workers: int = 2, processes: bool = True) -> Any:
    """A ``distributed.Client``: ``"auto"`` starts a ``LocalCluster`` of `n_workers` single-threaded
    workers; anything else is a scheduler address (``tcp://host:8786``)."""
    import distributed  # optional dependency (extra "dask"), loaded only when a cluster is used

    if not isinstance(scheduler, str) or not scheduler:
        raise ParameterError(f"--dask: expected a scheduler address or 'auto', got {scheduler!r}")
    if scheduler == "auto":
        cluster = distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=processes,
                                           dashboard_address=":0")  # type: ignore[no-untyped-call]
        return distributed.Client(cluster)  # type: ignore[no-untyped-call]
    try:
        return distributed.Client(scheduler, timeout=30)  # type: ignore[no-untyped-call]
    except OSError as err:
        raise ParameterError(f"--dask: cannot reach the scheduler at {scheduler}: {err}") from err


def dask_build_map(log: RobotLog, domain: Domain, params: BuildParams | None = None, *, client: Any = None,
                   scheduler: str = "auto", size: int = DEFAULT_PARTITION_RECORDS,
                   clip_outside: bool = False) -> MapResult:
    """:func:`~swarmtopo.pipeline.build_map` with the probability map on Dask.

    Parameters
    ----------
    log, domain, params
        As for :func:`~swarmtopo.pipeline.build_map`.
    client : distributed.Client, optional, keyword-only
        The cluster to use; if None, :func:`open_client` of `scheduler` (closed afterwards).
    scheduler : str, keyword-only
        ``"auto"`` (a local cluster of two workers) or a scheduler address.
    size : int, keyword-only
        Records per partition (default 200,000).
    clip_outside : bool, keyword-only
        As for :func:`~swarmtopo.pipeline.build_map` (the outside-domain gate runs first).

    Returns
    -------
    MapResult
        Equal to the local build to 1e-12 (the score to about 1e-15 relative); every stage after
        the score runs here.
    """
    clipped = check_outside(log, domain, clip_outside=clip_outside)  # the gate of build_map
    params = BuildParams() if params is None else params
    grid = domain_grid(domain, params.resolution)
    own = client is None
    client = open_client(scheduler) if own else client
    try:
        t0 = time.perf_counter()
        tiles = dask_score_tiles(scored_log(log, params), grid, params, client, size=size)
        tiles_s = time.perf_counter() - t0
    finally:
        if own:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    return build_from_tiles(log, domain, grid, params, tiles, tiles_s=tiles_s, clipped=clipped)
