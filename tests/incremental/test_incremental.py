"""IncrementalMap: any batches, any order -> the batch build's map (bitwise for the evidence score)."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.domain import load_domain
from swarmtopo.errors import LogFormatError, ParameterError
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams, IncrementalMap, build_map
from swarmtopo.probability import ProbabilityParams, path_segments, robot_score_tiles
from swarmtopo.swarm import SimulationParams, simulate

H = 0.05


@pytest.fixture(scope="module")
def domain():
    return load_domain("square-3")


@pytest.fixture(scope="module")
def log(domain):
    return simulate(domain, SimulationParams(n_robots=8, duration=30.0), rng=3)


def _columns(log: RobotLog) -> dict[str, np.ndarray]:
    cols = dict(log.columns())
    cols.pop("true_x", None)
    cols.pop("true_y", None)
    cols["seq"] = np.concatenate([np.arange(np.sum(log.robot == r)) for r in np.unique(log.robot)])
    return cols


def _take(cols: dict[str, np.ndarray], idx: np.ndarray) -> dict[str, np.ndarray]:
    return {k: v[idx] for k, v in cols.items()}


def _same(a, b, *, exact: bool = True) -> None:
    """Two MapResults agree map for map (bitwise, or 1e-12 on the float maps) and summary for summary."""
    for name in ("p_free", "coverage", "state"):
        x, y = getattr(a, name), getattr(b, name)
        if exact:
            assert np.array_equal(x, y), name
        else:
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12, err_msg=name)
    if exact:
        assert np.array_equal(a.probability.score, b.probability.score)
    else:
        np.testing.assert_allclose(a.probability.score, b.probability.score, rtol=1e-12, atol=0)
    assert np.array_equal(a.segmentation.labels, b.segmentation.labels)
    assert np.array_equal(a.agvd.mask, b.agvd.mask)
    sa, sb = a.summary(), b.summary()
    for s in (sa, sb):  # timings, and the numba compile time left out of them, vary between runs
        s.pop("timings_s")
        s.pop("compile_s", None)
    if exact:
        assert sa == sb
    else:
        assert sa.keys() == sb.keys()
        for key in ("n_obstacles", "verdict", "grid", "agvd", "log", "parameters"):
            assert sa.get(key) == sb.get(key), key


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_splits_and_orders_give_the_batch_map_bitwise(domain, log, seed):
    params = BuildParams(resolution=H)
    ref = build_map(log, domain, params)
    cols = _columns(log)
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(log))
    cuts = np.sort(rng.choice(np.arange(1, len(log)), size=int(rng.integers(1, 12)), replace=False))
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    for part in np.split(perm, cuts):
        inc.add(_take(cols, part))
    assert len(inc) == len(log)
    _same(inc.snapshot(), ref)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_segment_kernel_gives_the_batch_map_bitwise_in_any_order(domain, log, seed):
    params = BuildParams(resolution=H, probability=ProbabilityParams(kernel="segment"))
    ref = build_map(log, domain, params)
    point = BuildParams(resolution=H, probability=ProbabilityParams(kernel="point"))
    assert not np.array_equal(ref.probability.score, build_map(log, domain, point).probability.score)
    cols = _columns(log)
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(log))
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    for part in np.split(perm, np.sort(rng.choice(np.arange(1, len(log)), size=5, replace=False))):
        inc.add(_take(cols, part))
        inc.snapshot()  # a snapshot between batches: the groups that got records are re-accumulated
    _same(inc.snapshot(), ref)


@pytest.mark.parametrize("kernel", ["point", "segment"])
def test_time_ordered_stream_updates_tiles_in_place(domain, log, kernel):
    """Records that arrive in time order are added to their tiles at once (no rebuild); with the
    segment kernel, each adds the segment from its robot's previous record."""
    params = BuildParams(resolution=H, probability=ProbabilityParams(kernel=kernel))
    cols = _columns(log)
    order = np.lexsort((cols["seq"], cols["t"]))
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    first = order[: len(order) // 2]
    inc.add(_take(cols, first))
    inc.snapshot()
    for part in np.array_split(order[len(order) // 2:], 5):
        inc.add(_take(cols, part))
        assert not inc._dirty, "an in-order record should not mark its tile"
    seg = path_segments(log.mean, log.cov, log.robot, log.t, max_gap_s=2.0) if kernel == "segment" else log
    ref = robot_score_tiles(seg.mean, seg.cov, log.robot, inc.grid)
    assert np.array_equal(inc.score_tiles().tiles, ref.tiles)
    _same(inc.snapshot(), build_map(log, domain, params))


def test_more_robots_than_groups(domain):
    """Beyond 64 robots, groups hold several robots; the deal changes as robots arrive."""
    log = simulate(domain, SimulationParams(n_robots=70, duration=4.0), rng=5)
    params = BuildParams(resolution=0.1)
    cols = _columns(log)
    rng = np.random.default_rng(1)
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    for part in np.array_split(rng.permutation(len(log)), 4):
        inc.add(_take(cols, part))
    assert inc.score_tiles().n_groups == 64
    _same(inc.snapshot(), build_map(log, domain, params))


def test_resent_batches_add_nothing_and_snapshot_is_cached(domain, log):
    params = BuildParams(resolution=H)
    cols = _columns(log)
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    assert inc.add(cols) == len(log)
    first = inc.snapshot()
    assert inc.add(cols) == 0
    assert inc.add(_take(cols, np.arange(10))) == 0
    assert inc.snapshot() is first
    assert not inc.changed


def test_remove_robot_equals_a_build_without_it(domain, log):
    params = BuildParams(resolution=H)
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    inc.add(_columns(log))
    inc.snapshot()
    gone = int(log.robot[0])
    assert inc.remove_robot(gone) == int(np.sum(log.robot == gone))
    keep = log.robot != gone
    rest = RobotLog(log.robot[keep], log.t[keep], log.mean[keep], log.cov[keep], None, log.metadata)
    _same(inc.snapshot(), build_map(rest, domain, params))
    with pytest.raises(ParameterError, match="robot: expected one of the robots"):
        inc.remove_robot(gone)


def test_paper_score_agrees_to_1e12(domain, log):
    params = BuildParams(resolution=H, score="paper")
    cols = _columns(log)
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    for part in np.array_split(np.random.default_rng(4).permutation(len(log)), 3):
        inc.add(_take(cols, part))
    _same(inc.snapshot(), build_map(log, domain, params), exact=False)


def test_rows_and_robotlog_inputs(domain, log):
    params = BuildParams(resolution=H)
    cols = _columns(log)
    rows = [{k: float(v[i]) for k, v in cols.items()} for i in range(len(log))]
    a = IncrementalMap(domain, params, metadata=log.metadata)
    a.add(rows[::-1])
    b = IncrementalMap(domain, params, metadata=log.metadata)
    b.add(log)
    _same(a.snapshot(), b.snapshot())


def test_validation_is_the_log_readers_and_leaves_the_map_untouched(domain, log):
    params = BuildParams(resolution=H)
    inc = IncrementalMap(domain, params)
    cols = _take(_columns(log), np.arange(5))
    cols["var_x"] = cols["var_x"].copy()
    cols["var_x"][3] = -1.0
    with pytest.raises(LogFormatError) as err:
        inc.add(cols, source="upload")
    with pytest.raises(LogFormatError) as ref:
        RobotLog.from_columns(cols, source="upload", locate=lambda i: f"record {i}")
    assert str(err.value) == str(ref.value)
    assert "record 3" in str(err.value) and "var_x" in str(err.value)
    assert len(inc) == 0
    with pytest.raises(LogFormatError, match="missing required column"):
        inc.add({"robot": [0], "t": [0.0]})
    with pytest.raises(LogFormatError, match="seq"):
        inc.add({**_take(_columns(log), np.arange(2)), "seq": [0, -1]})
    with pytest.raises(ParameterError, match="at least one record"):
        inc.snapshot()


def test_outside_domain_gate_as_build_map(domain, log):
    """A batch with estimates far outside is refused whole; with clip_outside the snapshot warns as build_map."""
    params = BuildParams(resolution=H)
    cols = _columns(log)
    far = {k: v.copy() for k, v in cols.items()}
    far["x"][5] = 50.0
    inc = IncrementalMap(domain, params, metadata=log.metadata)
    with pytest.raises(LogFormatError, match="outside the domain") as err:
        inc.add(far)
    with pytest.raises(LogFormatError) as ref:
        build_map(RobotLog.from_columns({k: v for k, v in far.items() if k != "seq"}), domain, params)
    assert str(err.value) == str(ref.value)
    assert len(inc) == 0
    inc = IncrementalMap(domain, params, metadata=log.metadata, clip_outside=True)
    for part in np.array_split(np.arange(len(log)), 3):
        inc.add(_take(far, part))
    batch = RobotLog.from_columns({k: v for k, v in far.items() if k != "seq"}, metadata=log.metadata)
    _same(inc.snapshot(), build_map(batch, domain, params, clip_outside=True))
