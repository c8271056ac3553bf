"""The probability map on Dask (a LocalCluster of 2 in-process workers) equals the local build."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.domain import domain_grid, load_domain
from swarmtopo.errors import ParameterError
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams, build_map
from swarmtopo.pipeline._dask import chains, dask_build_map, dask_score_tiles, partition_records
from swarmtopo.probability import ProbabilityParams, robot_score_tiles
from swarmtopo.swarm import SimulationParams, simulate

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0")
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def setup():
    domain = load_domain("square-3")
    log = simulate(domain, SimulationParams(n_robots=12, duration=40.0), rng=2)
    return domain, log


def test_partitions_cover_every_record_once_by_group_and_time(setup):
    _, log = setup
    plan = partition_records(log, size=37, groups=5)
    seen = np.concatenate([plan.order[a:b] for _, a, b in plan.parts])
    assert np.array_equal(np.sort(seen), np.arange(len(log)))
    for g, a, b in plan.parts:
        idx = plan.order[a:b]
        robots = np.searchsorted(plan.robots, log.robot[idx])
        assert np.all(plan.group_of_robot[robots] == g)
        assert b - a <= 37
        assert np.all(np.diff(idx) > 0)  # the log's order (robot, then time) within a partition


@pytest.mark.parametrize("size", [40, 10_000])
def test_tiles_equal_the_local_tiles(setup, client, size):
    domain, log = setup
    params = BuildParams(resolution=0.05)
    grid = domain_grid(domain, 0.05)
    ref = robot_score_tiles(log.mean, log.cov, log.robot, grid)
    got = dask_score_tiles(log, grid, params, client, size=size)
    assert np.array_equal(got.robots, ref.robots) and np.array_equal(got.group_of_robot, ref.group_of_robot)
    # each group is one chain of partitions summed in record order on one worker, as locally
    assert np.array_equal(got.tiles, ref.tiles)


def test_the_paper_score_is_the_sum_of_the_local_tiles(setup, client):
    domain, log = setup
    grid = domain_grid(domain, 0.05)
    ref = robot_score_tiles(log.mean, log.cov, log.robot, grid).tiles.sum(axis=0)
    got = dask_score_tiles(log, grid, BuildParams(resolution=0.05, score="paper"), client, size=45)
    assert got.tiles.shape == (1, *grid.shape)
    np.testing.assert_allclose(got.tiles[0], ref, rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize(("size", "groups", "paper", "workers"),
                         [(37, 5, False, 2), (37, 5, True, 2), (1000, 5, True, 3), (10, 50, False, 4), (7, 1, False, 1)])
def test_chains_take_every_partition_once_and_balance_the_workers(setup, size, groups, paper, workers):
    _, log = setup
    plan = partition_records(log, size=size, groups=groups, paper=paper)
    out = chains(plan, workers)
    spans = sorted((a, b) for _, _, runs in out for a, b in runs)
    assert spans[0][0] == 0 and spans[-1][1] == len(log)
    assert all(b0 == a1 for (_, b0), (a1, _) in zip(spans, spans[1:]))  # a partition of the records
    assert all(b - a <= size for a, b in spans)
    owner = {}
    for g, a, b in plan.parts:
        for i in range(a, b):
            owner[i] = g
    for _, g, runs in out:  # a chain stays inside its group
        assert {owner[i] for a, b in runs for i in range(a, b)} == {g}
    load = np.zeros(workers)
    for w, _, runs in out:
        load[w] += sum(b - a for a, b in runs)
    if plan.n_groups == 1:  # one group: contiguous, nearly equal chains
        assert load.max() - load.min() <= 1
    else:  # one chain per group; greedy balancing leaves at most the largest group of imbalance
        biggest = max(sum(b - a for _, a, b in plan.parts if g == k) for k in range(plan.n_groups))
        assert len(out) == plan.n_groups and load.max() - load.min() <= biggest


@pytest.mark.parametrize("score", ["evidence", "paper", "evidence-segment"])
def test_dask_build_equals_the_local_build(setup, client, score):
    domain, log = setup
    kernel = "segment" if score.endswith("segment") else "point"
    params = BuildParams(resolution=0.05, score=score.split("-")[0], probability=ProbabilityParams(kernel=kernel))
    ref = build_map(log, domain, params)
    got = dask_build_map(log, domain, params, client=client, size=50)
    np.testing.assert_allclose(got.p_free, ref.p_free, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.probability.score, ref.probability.score, rtol=1e-12, atol=0)
    np.testing.assert_allclose(got.coverage, ref.coverage, rtol=0, atol=1e-12)
    assert np.array_equal(got.segmentation.labels, ref.segmentation.labels)
    assert np.array_equal(got.agvd.mask, ref.agvd.mask)
    assert got.summary()["verdict"] == ref.summary()["verdict"]


def test_bad_records_fail_before_any_task(setup, client):
    domain, log = setup
    cov = log.cov.copy()
    cov[3] = [[1.0, 2.0], [2.0, 1.0]]
    bad = RobotLog(log.robot, log.t, log.mean, cov, None, {})
    with pytest.raises(ParameterError):
        dask_build_map(bad, domain, BuildParams(resolution=0.05), client=client)


def test_cli_build_dask_auto(setup, tmp_path):
    """``swarmtopo build LOG --dask auto``: a LocalCluster of 2 worker processes, same map as the local build."""
    from swarmtopo.cli import main
    from swarmtopo.logs import write_log
    from swarmtopo.outputs import load_maps

    domain, log = setup
    path = tmp_path / "log.npz"
    write_log(log, path)
    args = [str(path), "--domain", "square-3", "--resolution", "0.05", "--no-figures", "--bootstrap", "10"]
    assert main(["build", *args, "-o", str(tmp_path / "local")]) == 0
    assert main(["build", *args, "-o", str(tmp_path / "dask"), "--dask", "auto"]) == 0
    a, b = load_maps(tmp_path / "local"), load_maps(tmp_path / "dask")
    np.testing.assert_allclose(a["p_free"], b["p_free"], rtol=0, atol=1e-12)
    assert np.array_equal(a["agvd"], b["agvd"]) and np.array_equal(a["obstacles"], b["obstacles"])
