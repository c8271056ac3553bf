"""The detection model's blur against the simulator's truth.

:func:`~swarmtopo.confidence.centre_fraction` predicts, from the map's ``sigma_eff``, the fraction
of the surrounding free score left at the centre of a disc obstacle; the verdict's detection
power rests on it. Here the prediction meets the score of real builds: a swarm is simulated on a
domain of five true discs (0.2-0.4 m across) and the score at each disc's centre, divided by the
median score of a ring of free space around it, is the observed fraction. The model must not
claim the map sharper than it is: the observed fraction may not exceed the predicted one, at the
paper's settings (blur mostly the path segments' spread) and in a long run of few robots (blur
mostly odometry drift). The reference is the true geometry and the simulated score, neither of
which the model sees.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.confidence import centre_fraction
from swarmtopo.domain import parse_shapes
from swarmtopo.pipeline import build_map
from swarmtopo.swarm import SimulationParams, simulate

DISCS = ((0.5, 0.5, 0.1), (1.5, 0.5, 0.125), (0.5, 1.5, 0.15), (1.5, 1.5, 0.2), (1.0, 1.0, 0.1))
DOMAIN = {"name": "discs", "width": 2.0, "height": 2.0,
          "obstacles": [{"circle": {"center": [x, y], "radius": r}} for x, y, r in DISCS]}


def observed_fractions(n_robots: int, duration: float, seed: int) -> tuple[float, list[tuple[float, float]]]:
    """``sigma_eff`` of the build and, per disc, (observed, predicted) centre fraction."""
    domain = parse_shapes(DOMAIN)
    log = simulate(domain, SimulationParams(n_robots=n_robots, duration=duration, speed=0.2), rng=seed)
    res = build_map(log, domain)
    assert res.probability is not None and res.assessment is not None
    score, grid = res.probability.score, res.grid
    sigma = float(res.assessment.model["sigma_eff_m"])
    h = grid.resolution
    ny, nx = grid.shape
    xx, yy = np.meshgrid(grid.origin[0] + (np.arange(nx) + 0.5) * h, grid.origin[1] + (np.arange(ny) + 0.5) * h)
    out = []
    for x, y, r in DISCS:
        d = np.hypot(xx - x, yy - y)
        centre = float(score[d <= h].mean())  # the cells within one cell of the centre
        free = float(np.median(score[(d > r + 0.1) & (d < r + 0.25)]))
        assert free > 0.0
        out.append((centre / free, centre_fraction(2.0 * r, sigma)))
    return sigma, out


@pytest.mark.parametrize(("n_robots", "duration", "seed"), [(50, 160.0, 3), (25, 800.0, 4)],
                         ids=["paper-settings", "long-drift"])
def test_no_disc_keeps_more_of_the_free_score_than_the_model_predicts(n_robots, duration, seed):
    sigma, fractions = observed_fractions(n_robots, duration, seed)
    assert 0.03 < sigma < 0.2  # a blur the discs' sizes can tell apart (the model is not at its limits)
    for observed, predicted in fractions:
        assert 0.0 <= observed <= predicted, (sigma, fractions)
    # the measurement sees the blur: the widest disc keeps less than each of the narrowest
    widest = fractions[3][0]
    assert all(widest < fractions[i][0] for i in (0, 4)), fractions
