"""A Nav2-style costmap of a build: lethal obstacles, the inscribed radius, then exponential decay.

The cost of a cell is Nav2's inflation layer's (``nav2_costmap_2d`` ``InflationLayer::computeCost``,
the same as ROS 1 ``costmap_2d``; parameters documented at
https://docs.nav2.org/configuration/packages/costmap-plugins/inflation.html): with ``d`` the
distance in metres from the cell centre to the centre of the nearest obstacle cell,

- ``d == 0`` (an obstacle cell): ``LETHAL_OBSTACLE = 254``;
- ``d <= robot_radius`` (the inscribed radius): ``INSCRIBED_INFLATED_OBSTACLE = 253``;
- ``robot_radius < d <= inflation_radius``:
  ``floor((253 - 1) * exp(-cost_scaling_factor * (d - robot_radius)))``;
- farther: ``FREE_SPACE = 0``;
- a cell of unknown state: ``NO_INFORMATION = 255`` (Nav2's default ``inflate_unknown: false``:
  unknown cells are neither inflated nor sources of inflation).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from .._validate import check_array, check_number
from ..outputs import STATE_OBSTACLE, STATE_UNKNOWN

__all__ = ["LETHAL", "INSCRIBED", "NO_INFORMATION", "FREE_SPACE", "inflation_cost", "nav2_costmap"]

LETHAL, INSCRIBED, NO_INFORMATION, FREE_SPACE = 254, 253, 255, 0


def inflation_cost(distance: np.ndarray, *, robot_radius: float, inflation_radius: float,
                   cost_scaling_factor: float) -> np.ndarray:
    """Nav2's inflation cost of distances to the nearest obstacle.

    Parameters
    ----------
    distance : ndarray of float
        Distance from each cell centre to the nearest obstacle cell centre, metres (0 on obstacles).
    robot_radius, inflation_radius : float
        The inscribed radius and the inflation radius, metres.
    cost_scaling_factor : float
        Decay rate of the cost beyond the inscribed radius, 1/m (Nav2's default 10).

    Returns
    -------
    ndarray of uint8
        Of the shape of `distance`.

    Examples
    --------
    >>> inflation_cost(np.array([0.0, 0.1, 0.3, 0.6]), robot_radius=0.1, inflation_radius=0.55,
    ...                cost_scaling_factor=10.0).tolist()
    [254, 253, 34, 0]
    """
    d = np.asarray(distance, dtype=np.float64)
    decay = np.floor((INSCRIBED - 1) * np.exp(-cost_scaling_factor * (d - robot_radius)))
    cost = np.where(d <= inflation_radius, decay, FREE_SPACE)
    cost = np.where(d <= robot_radius, INSCRIBED, cost)
    cost = np.where(d == 0.0, LETHAL, cost)
    out: np.ndarray = cost.astype(np.uint8)
    return out


def nav2_costmap(state: np.ndarray, resolution: float, *, robot_radius: float, inflation_radius: float,
                 cost_scaling_factor: float = 10.0) -> np.ndarray:
    """The costmap of a three-state map (row 0 the lowest y, like the map).

    Parameters
    ----------
    state : (ny, nx) ndarray of int
        0 free, 1 obstacle, 2 unknown.
    resolution : float
        Cell side, metres.
    robot_radius : float
        Inscribed radius, metres (>= 0).
    inflation_radius : float
        Inflation radius, metres (>= `robot_radius`).
    cost_scaling_factor : float, optional
        1/m, default 10 (Nav2's).

    Returns
    -------
    (ny, nx) ndarray of uint8
        The cost of every cell; see the module docstring. A map without obstacles is free
        (0) except for its unknown cells.

    Examples
    --------
    >>> s = np.zeros((1, 5), dtype=np.int8); s[0, 0] = 1; s[0, 4] = 2
    >>> nav2_costmap(s, 0.1, robot_radius=0.1, inflation_radius=0.25).tolist()
    [[254, 253, 92, 0, 255]]
    """
    s = check_array(state, "state", ndim=2)
    h = check_number(resolution, "resolution", low=0.0, low_open=True)
    r = check_number(robot_radius, "robot_radius", low=0.0)
    check_number(inflation_radius, "inflation_radius", low=r)
    check_number(cost_scaling_factor, "cost_scaling_factor", low=0.0)
    obstacle = s == STATE_OBSTACLE
    if obstacle.any():
        distance = ndimage.distance_transform_edt(~obstacle, sampling=h)
    else:
        distance = np.full(s.shape, math.inf)
    cost = inflation_cost(distance, robot_radius=r, inflation_radius=inflation_radius,
                          cost_scaling_factor=cost_scaling_factor)
    cost[s == STATE_UNKNOWN] = NO_INFORMATION
    return cost
