"""Stage 3: the approximate Generalized Voronoi Diagram by wave propagation (paper Sec. IV-A3).

The input is the obstacle segmentation of stage 2: ``obstacles`` (0 free, ``1..N_O`` interior
obstacles, -1 occupied cells of components attached to the walls) and ``boundary`` (``i`` on
:math:`\\partial\\mathcal{O}_i`, -1 on the boundary of wall components, 0 elsewhere).

Sites and labels
----------------
There are ``N_O + 4`` sites: obstacle ``i`` has label ``i`` and the four walls have labels
``N_O + 1 .. N_O + 4`` (south = the ``iy = 0`` side, east, north, west). The walls are a virtual
one-cell frame just outside the grid: frame row ``iy = -1`` (corners included) is south, row
``iy = ny`` (corners included) north, column ``ix = nx`` east and column ``ix = -1`` west. A
wall-attached cell (-1) takes the label of the nearest grid edge *among those its 4-connected
component touches* (ties in the order south, east, north, west; :func:`wall_edge_labels`), so a
bar standing on the south wall is all "south" and the corridor between it and the west wall keeps
its Voronoi branch.

Methods
-------
``"euclidean"`` (default)
    8-neighbour multi-source Dijkstra that propagates each cell's nearest source cell
    (vector propagation) with the exact squared Euclidean distance between cell centres as the
    priority, so labels and distances are those of the Euclidean distance transform up to rare
    one-cell differences. Every 4-adjacent pair of cells with different labels then gets one
    free cell marked (the one closer to the bisector of the two sources). The marked set
    separates the label regions, so every obstacle lies in its own hole; holes without an
    obstacle (label regions split by the marking) are filled, the set is thinned by a
    topology-preserving directional thinning, and components sharing a free region are joined
    by shortest free paths. The result is checked: one hole per obstacle, each containing
    exactly that obstacle, and one component per free 8-component that holds AGVD cells.
``"literal"``
    Lines 17-34 of Algorithm 1 as printed, on the same sites: 4-neighbours, unit distances
    (so ``src`` is the 4-neighbour path length), marking the neighbour ``q`` of line 24. Kept for
    comparison: it gives thick and broken sets without the obstacle loops (e.g. ``b1 = 0`` on a
    disc, an L and a 3x3 grid of pillars) and may mark obstacle boundary cells; marks on the
    virtual frame and on unknown cells are dropped.

Roadmaps
--------
``roadmap="gvd"`` (the default of :func:`wave_propagation`) is the paper's pure GVD above, bit for
bit. ``roadmap="corridors"`` (the default of the builds, :class:`GvdParams`) is for real maps,
where most walls are attached to the map's frame: every interior obstacle is its own site, the
frame and the wall-attached components are sites whose mutual GVD edges count only where they
line a corridor, and the roadmap is the GVD of the interior obstacles plus the medial axis of
every corridor and dead end (two nearest obstacle points seen at 120 degrees or more), the
deepest places (local maxima of the clearance of at least 3 cells) and nothing else: an exact
Euclidean feature transform, a distance-ordered homotopic thinning (a deformation retract of
the free space: one component per free region, one loop around each interior obstacle) and no
joining by shortest paths. All of it is O(M); see :mod:`swarmtopo.gvd._corridors`.

Unknown cells
-------------
``wave_propagation(..., unknown=mask)`` blocks the unknown cells (``Segmentation.state == 2``)
like obstacles: the sites become the blocked 4-components (:func:`blocked_sites`), each interior
unknown region is a site of its own (labels ``N_O + 1 .. N_O + U``, then the walls), the AGVD never
lies on an unknown cell (with either method) and, for ``"euclidean"``, has ``b1 = N_O + U``.

The functions :func:`reference_gvd`, :func:`gvd_error` and :func:`betti_numbers` (that of
:mod:`swarmtopo._digital`) are the independent checks used by the evaluation, the tests and the
benchmarks. The options and their allowed values are :class:`GvdParams`.

Modules
-------
``_params`` (:class:`GvdParams`), ``_sites`` (input checks, site labels, wall edge labels, cell
kinds), ``_wave`` (the Euclidean wave driver), ``_literal`` (Algorithm 1 as printed),
``_corridors`` and ``_corridor_kernels`` (the corridors roadmap),
``_repair`` (hole filling, thinning, joining), ``_verify`` (the topology check), ``_kernels``
(every numba kernel), ``_reference`` (the exact discrete GVD and the set distance), ``_agvd``
(:class:`AGVD` and :func:`wave_propagation`).
"""

from .._digital import betti_numbers
from ._agvd import AGVD, keep_clear, wave_propagation
from ._params import GvdParams
from ._reference import gvd_error, reference_gvd
from ._sites import WALL_NAMES, blocked_sites, wall_edge_labels

__all__ = ["AGVD", "GvdParams", "WALL_NAMES", "betti_numbers", "blocked_sites", "gvd_error", "keep_clear",
           "reference_gvd", "wall_edge_labels", "wave_propagation"]
