"""Robots never cut an obstacle corner or slip through a one-pixel diagonal pinch."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.domain import load_domain
from swarmtopo.swarm import SimulationParams, simulate


@pytest.mark.parametrize("name", ["square-4", "movingai-arena.yaml", "depot.yaml"])
def test_every_step_segment_is_free(name, shared_maps_dir, segment_reference):
    spec = shared_maps_dir / name if name.endswith(".yaml") else name
    domain = load_domain(spec)
    log = simulate(domain, SimulationParams(n_robots=60, duration=30, record_interval=0.1), rng=11)
    for r in np.unique(log.robot):
        p = log.true_pos[log.robot == r]
        assert segment_reference(domain, p[:-1], p[1:]).all()
