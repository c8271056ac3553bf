"""Occupancy probabilities, the Eq. 2 score and the free-space probability map.

This is stage IV-A1 of the paper (Ramachandran et al., "A Probabilistic Approach to Automated
Construction of Topological Maps using a Stochastic Robotic Swarm"). Every position record
``d = (mu, Sigma)`` of every robot is a bivariate Gaussian. For each grid cell ``m_i`` the
probability ``p_ijk`` that the robot was in the cell is the *exact* integral of that Gaussian
over the cell rectangle (not the density at the centre), the cell score is (Eq. 2)

.. math:: s_i = \\sum_{j,k} \\log \\frac{1}{1 - p_{ijk}} = -\\sum_{j,k} \\operatorname{log1p}(-p_{ijk}),

and the score is rescaled to ``s_c in [0, C]`` and turned into the probability of the cell being
free, ``p_f = 1 - exp(-s_c)``.

Numerics
--------
* Rectangle probabilities are four-corner differences of the bivariate normal CDF evaluated on
  the ``(nx+1) x (ny+1)`` corner lattice of each Gaussian's support box, so that every corner is
  evaluated once per Gaussian. The CDF is Genz's double-precision version of the
  Drezner-Wesolowsky method (Gauss-Legendre with 6/12/20 nodes for ``|rho|`` below 0.3/0.75/0.925
  and the asymptotic expansion for ``|rho| >= 0.925``), accurate to about 1e-15 absolute. For
  ``|rho| < 0.925`` the product part ``Phi(u) Phi(v)`` of the CDF is differenced separably, which
  keeps the dominant part of each cell probability as accurate as a 1-D difference.
* ``rho == 0`` exactly (which includes every covariance with a zero variance) uses the separable
  product of 1-D normal CDF differences.
* A zero variance along an axis is a point mass on that axis: the standardised coordinate of an
  edge is ``+inf`` if the edge is greater than the mean and ``-inf`` otherwise, so a point on a
  cell edge belongs to the cell above/right of it, which matches the half-open cell convention of
  :class:`~swarmtopo.grid.Grid`. ``|rho| == 1`` (rank-1 covariance) is handled by the CDF.
* Standardised coordinates beyond +-40 are treated as +-inf (``Phi(-40)`` underflows to zero).
* Each Gaussian only touches the cells whose extent reaches within ``support_sigmas`` marginal
  standard deviations of its mean along both axes (clipped to the grid). The mass left out is at
  most ``4 * Phi(-support_sigmas)`` per Gaussian (about 3.9e-9 for the default 6).
* ``p`` is capped at ``P_CAP = 1 - 1e-12`` in Eq. 2 so that a point mass (p = 1) contributes the
  finite term ``-log(1e-12) ~= 27.63`` instead of infinity.
* Covariances are accepted when finite, symmetric to ``1e-9 * max(|c00|, |c11|)`` and with
  smallest eigenvalue ``>= -1e-9 *`` the largest; a correlation that rounding puts just outside
  ``[-1, 1]`` is clipped. Anything else raises :class:`~swarmtopo.errors.ParameterError` naming
  the first offending sample index.
* The score is accumulated in parallel over bands of grid rows: every cell is written by exactly
  one band and its terms are added in sample order, so the result is bitwise identical for the same
  input whatever the number of threads.

Score tiles and coverage
------------------------
:func:`robot_score_tiles` splits the score into one tile per group of robots (their sum is the
score), so that robots can be resampled cheaply (:mod:`swarmtopo.confidence`).
:func:`coverage_map` gives each cell the probability that, were it free, well-localised records
would have covered it (a Poisson model of visits; derivation in its docstring).
:func:`path_segments` turns consecutive records of a robot into records of the path segment
between them (the evidence score's ``kernel="segment"``).

Modules
-------
``_params`` (:class:`ProbabilityParams`, the option checks), ``_checks`` (input validation),
``_bvn`` (the bivariate normal CDF), ``_kernels`` (compiled support boxes, cell blocks and the
score accumulation), ``_records`` (records checked once, accumulated by subsets), ``_map`` (the
probability map), ``_tiles`` (per-group score tiles), ``_coverage`` (the coverage map) and
``_segments`` (path-segment records). The slow, independent reference of the score (every
cell x every sample, Owen's T) lives with the tests, in
``tests/_reference/probability.py``.
"""

from ._bvn import bivariate_normal_cdf
from ._coverage import Coverage, blur_sigma, coverage_map, median_step
from ._kernels import MIN_MASS, P_CAP
from ._map import (
    ProbabilityMap,
    cell_probabilities,
    occupancy_score,
    probability_map,
    rescale_score,
    scaled_probability,
)
from ._params import ProbabilityParams
from ._segments import PathSegments, path_segments
from ._tiles import ScoreTiles, robot_score_tiles

#: The rescaling methods accepted by :func:`rescale_score` and :func:`probability_map`.
RESCALE_METHODS: tuple[str, ...] = ProbabilityParams.RESCALES

__all__ = [
    "MIN_MASS",
    "P_CAP",
    "RESCALE_METHODS",
    "Coverage",
    "PathSegments",
    "ProbabilityMap",
    "ProbabilityParams",
    "ScoreTiles",
    "bivariate_normal_cdf",
    "blur_sigma",
    "cell_probabilities",
    "coverage_map",
    "median_step",
    "occupancy_score",
    "path_segments",
    "probability_map",
    "rescale_score",
    "scaled_probability",
    "robot_score_tiles",
]
