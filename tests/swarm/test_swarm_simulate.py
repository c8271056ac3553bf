"""simulate(): log layout, metadata, determinism, start poses, progress, round trip."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import swarmtopo
from swarmtopo.domain import load_domain
from swarmtopo.errors import ParameterError
from swarmtopo.logs import read_log, write_log
from swarmtopo.swarm import SimulationParams, simulate

# shared/ lives beside the repository (see tests/conftest.py); skip the map when it is absent.
_MAP_PATH = Path(__file__).resolve().parents[2].parent / "shared" / "maps" / "movingai-arena.yaml"
MAP_SERVER = str(_MAP_PATH)
MAP_SERVER_PARAM = pytest.param(MAP_SERVER, id="movingai-arena",
                                marks=pytest.mark.skipif(not _MAP_PATH.exists(), reason=f"{_MAP_PATH} is missing"))
SHORT = SimulationParams(n_robots=12, duration=6.0)


def _arrays(log):
    return (log.robot, log.t, log.mean, log.cov, log.true_pos)


def test_log_layout_and_metadata():
    domain = load_domain("arena")
    log = simulate(domain, SHORT, rng=7)
    assert len(log) == 12 * 7 and log.n_robots == 12 and log.has_truth
    assert log.robot.dtype == np.int64 and log.t.dtype == np.float64
    assert log.mean.shape == (84, 2) and log.cov.shape == (84, 2, 2) and log.true_pos.shape == (84, 2)
    np.testing.assert_array_equal(log.robot, np.repeat(np.arange(12), 7))
    np.testing.assert_array_equal(log.t, np.tile(np.arange(7.0), 12))
    assert log.metadata == {
        "domain": domain.to_dict(),
        "parameters": SHORT.to_dict(),
        "seed": 7,
        "version": swarmtopo.__version__,
        "generator": "swarmtopo.simulate",
    }
    json.dumps(log.metadata)


def test_record_times_follow_record_interval():
    p = SimulationParams(n_robots=3, duration=2.05, dt=0.05, record_interval=0.5)
    log = simulate("square-1", p, rng=0)
    np.testing.assert_allclose(log.t[:5], [0.0, 0.5, 1.0, 1.5, 2.0])
    assert len(log) == 15


@pytest.mark.parametrize("spec", ["arena", "square-3", MAP_SERVER_PARAM])
def test_start_is_exact_and_near_the_boundary(spec):
    p = SimulationParams(n_robots=50, duration=2.0)
    domain = load_domain(spec)
    log = simulate(domain, p, rng=1)
    first = log.t == 0
    start = log.true_pos[first]
    np.testing.assert_array_equal(log.mean[first], start)
    np.testing.assert_array_equal(log.cov[first], 0.0)
    assert domain.is_free(start[:, 0], start[:, 1]).all()
    xmin, ymin, xmax, ymax = domain.bounds
    to_edge = np.min([start[:, 0] - xmin, xmax - start[:, 0], start[:, 1] - ymin, ymax - start[:, 1]], axis=0)
    assert (to_edge <= p.start_band + 1e-12).all(), spec
    d, _ = cKDTree(start).query(start, k=2)
    assert d[:, 1].min() > p.sensing_radius
    # spread all around the boundary, not piled in one corner
    assert np.ptp(start[:, 0]) > 0.8 * domain.width and np.ptp(start[:, 1]) > 0.8 * domain.height
    assert (log.cov[~first][:, 0, 0] > 0).any()


def test_crowded_band_is_widened():
    p = SimulationParams(n_robots=300, duration=1.0)
    log = simulate("square-3", p, rng=2)
    start = log.true_pos[log.t == 0]
    d, _ = cKDTree(start).query(start, k=2)
    assert d[:, 1].min() > p.sensing_radius
    to_edge = np.min([start[:, 0], 2 - start[:, 0], start[:, 1], 2 - start[:, 1]], axis=0)
    assert np.sum(to_edge <= 0.1) > 150  # the band is filled first
    assert to_edge.max() <= 0.4 + 1e-12  # then widened only as far as needed


def test_impossible_crowd_raises():
    # more than hexagonal packing allows: refused at once
    with pytest.raises(ParameterError, match="n_robots = 2000 robots cannot be more than sensing_radius"):
        simulate("square-1", SimulationParams(n_robots=2000, duration=1.0), rng=0)
    # denser than random placement can reach even over the whole domain
    with pytest.raises(ParameterError, match="cannot place n_robots = 1000 robots"):
        simulate("square-1", SimulationParams(n_robots=1000, duration=1.0), rng=0)


def test_same_seed_same_log_and_different_seeds_differ():
    domain = load_domain("square-4")
    a = simulate(domain, SHORT, rng=123)
    b = simulate(domain, SHORT, rng=123)
    c = simulate(domain, SHORT, rng=np.random.default_rng(123))
    for x, y, z in zip(_arrays(a), _arrays(b), _arrays(c)):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x, z)
    assert a.metadata == b.metadata and c.metadata["seed"] is None
    d = simulate(domain, SHORT, rng=124)
    assert not np.array_equal(a.true_pos, d.true_pos)
    assert not np.array_equal(a.mean[a.t > 0], d.mean[d.t > 0])


def test_no_seed_records_a_seed_that_reproduces_the_run():
    log = simulate("square-1", SHORT)
    seed = log.metadata["seed"]
    assert isinstance(seed, int)
    again = simulate("square-1", SHORT, rng=seed)
    np.testing.assert_array_equal(log.true_pos, again.true_pos)
    np.testing.assert_array_equal(log.cov, again.cov)


def test_progress_callback():
    calls = []
    simulate("square-1", SimulationParams(n_robots=3, duration=2.55), rng=0, progress=lambda d, t: calls.append((d, t)))
    assert calls[0] == (0, 25) and calls[-1] == (25, 25)
    done = [c[0] for c in calls]
    assert done == sorted(done) and all(t == 25 for _, t in calls)
    assert (10, 25) in calls and (20, 25) in calls


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_log_round_trips_through_the_validating_reader(tmp_path, suffix):
    log = simulate("arena", SHORT, rng=9)
    back = read_log(write_log(log, tmp_path / f"log{suffix}"))
    np.testing.assert_array_equal(back.robot, log.robot)
    np.testing.assert_allclose(back.mean, log.mean, rtol=0, atol=0)
    np.testing.assert_allclose(back.cov, log.cov, rtol=0, atol=0)
    np.testing.assert_allclose(back.true_pos, log.true_pos, rtol=0, atol=0)
    assert back.metadata == log.metadata
    assert back.nees() == pytest.approx(log.nees(), rel=1e-12)


def test_estimate_stays_close_to_truth_on_a_large_domain():
    p = SimulationParams(n_robots=20, duration=30.0)
    log = simulate("large", p, rng=3)
    err = np.linalg.norm(log.true_pos - log.mean, axis=1)
    sd = np.sqrt(log.cov[:, 0, 0] + log.cov[:, 1, 1])
    assert err.max() < 6 * sd.max()
    assert np.isfinite(log.nees())
