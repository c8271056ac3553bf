"""The outside-domain gate of a build: far outside refused, near the walls kept, --clip-outside keeps all."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmtopo.domain import Domain
from swarmtopo.errors import LogFormatError
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline._outside import OUTSIDE_SIGMAS, check_outside, far_outside


def _log(points, sigmas):
    k = len(points)
    cov = np.zeros((k, 2, 2))
    cov[:, 0, 0] = np.asarray(sigmas)[:, 0] ** 2
    cov[:, 1, 1] = np.asarray(sigmas)[:, 1] ** 2
    return RobotLog(np.zeros(k, np.int64), np.arange(k, dtype=float), np.asarray(points, dtype=float), cov)


@given(pts=st.lists(st.tuples(st.floats(-10, 12), st.floats(-10, 12), st.floats(0, 1), st.floats(0, 1)),
                    min_size=1, max_size=20))
def test_far_outside_matches_a_per_record_reference(pts):
    domain = Domain("d", 2.0, 1.5, (0.5, -0.5))
    log = _log([(x, y) for x, y, _, _ in pts], [(sx, sy) for _, _, sx, sy in pts])
    got = far_outside(log, domain)
    for i, (x, y, sx, sy) in enumerate(pts):
        dx = max(0.5 - x, x - 2.5, 0.0)
        dy = max(-0.5 - y, y - 1.0, 0.0)
        margin = 1e-6 * 2.0
        # the mean's distance outside the box along each axis against 6 of its own sigma
        assert got[i] == (dx > OUTSIDE_SIGMAS * np.sqrt(sx * sx) + margin or dy > OUTSIDE_SIGMAS * np.sqrt(sy * sy) + margin)


def test_refused_by_default_and_kept_with_a_warning():
    domain = Domain("d", 2.0, 2.0)
    log = _log([(1.0, 1.0), (52.0, 1.0), (1.0, 2.0 + 5.9 * 0.1)], [(0.1, 0.1)] * 3)
    with pytest.raises(LogFormatError, match=r"1 of 3 position estimates .* --clip-outside"):
        check_outside(log, domain)
    (line,) = check_outside(log, domain, clip_outside=True)
    assert line.startswith("1 of 3 position estimates") and "--clip-outside" in line
    assert check_outside(_log([(1.0, 1.0)], [(0.0, 0.0)]), domain) == ()
