"""The swarm simulator: stochastic robots, their odometry EKF and the recorded logs.

Public names::

    SimulationParams                     # frozen dataclass, defaults from paper Sec. V-A
    simulate(domain, params, *, rng=None, progress=None) -> RobotLog

The building blocks (start poses, motion kernel, collision test, EKF) are in the private
modules ``_motion`` and ``_ekf``.
"""

from ._params import SimulationParams
from ._simulate import simulate

__all__ = ["SimulationParams", "simulate"]
