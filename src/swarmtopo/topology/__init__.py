"""Persistent homology of the probability map (paper Section IV-A1).

The filtration
--------------
For a filtration parameter ``delta`` the paper's complex ``K_delta`` has a vertex at the centre
of every cell with ``p_free >= 1 - delta``, an edge between 8-neighbouring vertices and every
triangle of that graph (the flag, or clique, complex). Each cell therefore enters at its
*filtration value* ``f = 1 - p_free`` and ``delta`` runs from ``delta_min = 0.1`` to
``delta_max = 0.9``:

- a cell with ``f < delta_min`` is already present at ``delta_min``: it enters at ``delta_min``;
- a cell with ``f > delta_max`` never enters.

Closed pixels have a common point iff they are pairwise 8-neighbours iff they lie in one 2x2
block, so the flag complex of the 8-neighbour graph is the nerve of the closed pixels and, by the
(persistent) nerve lemma, ``K_delta`` is homotopy equivalent, functorially in ``delta``, to the
union of the closed pixels with ``f <= delta`` (only its 2-skeleton matters for H0 and H1).
That union is exactly the sublevel set of the cubical complex in the *T-construction* (pixels
are the top-dimensional cells, lower cells take the minimum of their cofaces), so both
filtrations have the same barcode once zero-length bars are dropped.
:func:`persistent_homology` computes it with a cubical library (fast); the tests' reference,
``tests/_reference/flag_complex.py``, builds the explicit flag complex with
:class:`gudhi.SimplexTree` (what JavaPlex would build) and agrees bar for bar. The
V-construction (``cripser.computePH``) would give 4-connectivity and is *not* used.

Float convention (shared with :mod:`swarmtopo.segmentation`)
------------------------------------------------------------
``f`` is always computed once as ``f = 1.0 - p_free`` in float64 (:func:`cell_values`) and every
membership test is made on that array:

- cell in ``K_delta``  <=>  ``f <= delta``;
- cell is an obstacle at ``delta``  <=>  ``f > delta`` (:func:`obstacle_mask`).

Bar ends returned by the libraries are copies of entries of ``f`` (or ``delta_min``), so
``delta_opt`` compares exactly against ``f``. ``alpha_opt = 1 - delta_opt`` is chosen so that
``1.0 - alpha_opt`` selects exactly the same cells as ``delta_opt`` on the analysed map (it is
``1.0 - delta_opt`` itself except in rare rounding cases, where it is moved by an ulp or so);
the segmentation turns an ``alpha`` back into ``delta = 1.0 - alpha``, or takes ``delta``
directly. Comparing ``p_free < alpha`` directly would not be consistent with ``f``.

Bars
----
Bars are half-open intervals ``[birth, death)`` in ``delta`` units: a class is alive in
``K_delta`` for ``birth <= delta < death``. After the clipping above, bars of zero length are
dropped, bars born after ``delta_max`` are absent and bars dying after ``delta_max`` (including
essential classes, which the libraries report as ``inf`` / ``DBL_MAX``) are *arrows*, stored with
``death=None``.

``delta_opt``
-------------
The paper defines ``delta_opt`` as the minimum ``delta`` at which all topological features are
captured and computes it "in practice" as the largest ``delta`` spanned by a bar that is not an
arrow, i.e. the largest finite death. A feature that is an arrow but is born after that value is
not captured before its birth, so here::

    delta_opt = max({delta_min} | {death of finite bars} | {birth of arrows})

With this rule the complex at ``delta_opt`` has exactly ``n_components`` components and
``n_obstacles`` holes, and by Alexander duality the holes are the 4-connected components of
``f > delta_opt`` that do not touch the grid boundary (the duality used by the segmentation).
With no bars at all (every cell has ``p_free < 1 - delta_max``: empty complex), the barcode is
empty, ``n_components = n_obstacles = 0`` and ``delta_opt = delta_min``.

Locations and significant features
----------------------------------
``persistent_homology(..., locations=True)`` also gives every bar the cells ``(iy, ix)`` that
create and kill it (cripser's ``location="yes"``); the death cell of an H1 bar lies in its hole.
:func:`h1_death_cells` gives the H1 bars' death cells and persistences as arrays, without the
:class:`Bar` objects (the bootstrap's resamples).
:func:`significant_features` turns the H1 bars into :class:`Feature` objects with persistence
``min(death, delta_max) - birth`` and the significance rule ``persistence > pi*``, ``pi* = z
sqrt(2) sigma_p`` (:func:`significance_threshold`), which counts obstacles that the blur closes
before ``delta_max`` (persistent finite bars) and not short-lived pockets.

Modules
-------
``_params`` (:class:`TopologyParams` and its checks), ``_filtration`` (cell and entry values, the
obstacle mask), ``_barcode`` (:class:`Bar`, :class:`Barcode` and their assembly from raw pairs),
``_persistence`` (the cubical backends, :func:`persistent_homology` and :func:`h1_death_cells`) and ``_features``
(:class:`Feature`, :func:`significant_features`).
"""

from ._barcode import Bar, Barcode
from ._features import FINITE_SIGMA_FACTOR, Feature, feature_threshold, significance_threshold, significant_features
from ._filtration import NEVER_ENTERS, cell_values, filtration_values, obstacle_mask
from ._params import TopologyParams
from ._persistence import h1_death_cells, persistent_homology

#: Cubical backends accepted by :func:`persistent_homology`.
BACKENDS: tuple[str, ...] = TopologyParams.BACKENDS

__all__ = [
    "BACKENDS",
    "NEVER_ENTERS",
    "Bar",
    "Barcode",
    "FINITE_SIGMA_FACTOR",
    "Feature",
    "feature_threshold",
    "TopologyParams",
    "cell_values",
    "filtration_values",
    "h1_death_cells",
    "obstacle_mask",
    "persistent_homology",
    "significance_threshold",
    "significant_features",
]
