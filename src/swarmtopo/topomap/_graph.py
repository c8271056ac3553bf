"""The roadmap graph of an AGVD cell set: junctions and endpoints joined by chains of cells.

Construction (:func:`build_graph`), in named phases
---------------------------------------------------
The phases are plain functions of explicit data, each tested on its own: 1-4 and the hand-over
of thinned cells are in :mod:`swarmtopo.topomap._cells` (:func:`~._cells.thin_blocks`,
:func:`~._cells.cell_graph`, :func:`~._cells.find_nodes`, :func:`~._cells.trace_chains`,
:func:`~._cells.assign_removed`), the geometry and clearance here (:func:`assemble`,
:func:`attach_clearance`) and step 5 is :func:`normalise`.

1. **Thinning of 2x2 blocks.** Cells of full 2x2 blocks that are *simple* (removing them does not
   change the topology of an 8-connected set with a 4-connected background) are removed one at a
   time until none is left. The pipeline's AGVD is already thin, so this rarely does anything;
   the removed cells are handed to the element (node or edge) of the nearest kept cell.
2. **Reduced adjacency.** Two cells are adjacent when they are 4-neighbours, or diagonal
   neighbours with neither of the two cells they share as 4-neighbours in the set. Dropping the
   other diagonals is a sequence of elementary collapses of the 8-adjacency clique complex, so the
   reduced graph has the homotopy type of the cell set (except for full 2x2 blocks, which step 3
   folds into nodes).
3. **Nodes.** Junction cells (three or more reduced neighbours, or in a full 2x2 block) are
   grouped into clusters of adjacent junction cells. A cluster whose reduced cycle rank minus its
   number of full blocks is 0 (a contractible cluster) becomes one node; a cluster surrounding a
   hole (rare) is split into one node per cell (per group of 2x2 blocks), so no cycle is lost.
   Endpoint cells (at most one neighbour) are nodes too, an isolated cell is a node of degree 0.
4. **Edges.** From every node cell, each neighbour outside the node starts a walk along the
   degree-2 cells until a node cell is reached; the walk is an edge (a self-loop when it comes
   back to its own node). A component made of degree-2 cells only (a pure cycle) gets a node at
   its lowest-index cell and one self-loop.
5. **Normalisation.** Nodes of degree 2 without a self-loop (a junction cluster with only two
   branches) are dissolved into the edge through them, so every node is a junction (degree >= 3),
   an endpoint (1), an isolated cell (0) or the one node of a pure cycle (a self-loop only).

Every AGVD cell belongs to exactly one node or edge (node attribute ``cells`` and edge attribute
``cells``), and the graph is a :class:`networkx.MultiGraph` whose cycle rank ``E - V + C`` equals
the first Betti number of the cell set.

Attributes
----------
Graph: ``resolution`` (m), ``origin`` ([x0, y0], m), ``shape`` ([ny, nx]), ``n_obstacles``,
``pruned_cells`` (``[[iy, ix], ...]``, cells removed by :func:`~swarmtopo.topomap.prune`);
``n_unknown`` (the interior unknown regions, each a hole of the roadmap, so the cycle rank is
``n_obstacles + n_unknown``) only when the map has unknown cells, and ``clearance_margin_m`` only
when a positive margin was subtracted.

Node ``n``: ``x``, ``y`` (m, centre of the node's representative cell), ``kind`` (``"junction"``,
``"endpoint"``, ``"isolated"`` or ``"cycle"``), ``cells`` (``[[iy, ix], ...]``), ``clearance``
(m, at ``(x, y)``).

Edge ``(u, v, key)``: ``polyline`` (``[[x, y], ...]``, m, cell centres from the node named by
``polyline_from`` to the other end node, both end points being the nodes' ``(x, y)``; a diagonal
step that would touch the corner of an occupied cell goes through the centre of the free cell it
passes instead, see :func:`_corner_free_polyline`),
``polyline_from`` (node id), ``cells`` (the edge's own cells, ``[[iy, ix], ...]``, in order along
the chain), ``length`` (m), ``min_clearance`` (m, exact minimum along the polyline),
``mean_clearance`` (m, length-weighted mean along the polyline), ``inv_clearance`` (the
dimensionless ``∫ ds / c``, used by the clearance-favouring cost).

Clearance is defined in :mod:`swarmtopo.topomap._clearance`. With a ``state`` map, unknown cells
(``state == 2``) are blocked like occupied cells: clearances are measured to the squares of the
obstacle, wall *and unknown* cells. With ``clearance_margin_m = m > 0`` every reported clearance
(``min_clearance``, ``mean_clearance`` and the nodes' ``clearance``) is ``max(c - m, 0)``: a lower
bound of the true clearance when the map's blocked cells may sit up to ``m`` (the positional blur
``sigma_eff``) away from the true obstacle edges. ``inv_clearance`` (a cost, not a bound) keeps
the map's exact clearance.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

import networkx as nx
import numpy as np

from .._validate import check_number
from ..errors import ParameterError
from ..grid import Grid
from ..gvd import blocked_sites
from ._cells import CellGraph, Skeleton, assign_removed, block_cells, cell_graph, find_nodes, thin_blocks, trace_chains
from ._clearance import ClearanceField, polyline_length
from ._edit import cycle_rank, dissolvable, dissolve, edge_polyline, graph_cells, relabel, set_kinds

__all__ = ["assemble", "attach_clearance", "build_graph", "cycle_rank", "edge_polyline", "graph_cells", "normalise"]


def check_state(state: object, shape: tuple[int, ...]) -> np.ndarray | None:
    """`state` as a (ny, nx) int8 array of 0/1/2 (None stays None), or ParameterError."""
    if state is None:
        return None
    st = np.asarray(state)
    if st.shape != tuple(shape) or not np.issubdtype(st.dtype, np.integer):
        raise ParameterError(f"state: expected a (ny, nx) = {tuple(shape)} integer array, got shape {st.shape}, "
                             f"dtype {st.dtype}")
    if st.size and (st.min() < 0 or st.max() > 2):
        raise ParameterError(f"state: expected values 0 (free), 1 (obstacle) and 2 (unknown), got "
                             f"{sorted(set(np.unique(st).tolist()) - {0, 1, 2})[:5]}")
    return st.astype(np.int8)


def blocked_cells(obstacles: np.ndarray, state: np.ndarray | None) -> np.ndarray:
    """(ny, nx) bool: occupied cells (``obstacles != 0``) and unknown cells (``state == 2``)."""
    blocked: np.ndarray = np.asarray(obstacles) != 0
    if state is not None:
        blocked = blocked | (state == 2)
    return blocked


def _check_inputs(agvd: object, obstacles: object, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid: expected a swarmtopo.grid.Grid, got {type(grid).__name__}")
    m = np.asarray(agvd)
    if m.ndim != 2 or m.shape != tuple(grid.shape):
        raise ParameterError(f"agvd: expected a (ny, nx) = {tuple(grid.shape)} bool array, got shape {m.shape}")
    if m.dtype != np.bool_:
        if not np.issubdtype(m.dtype, np.integer) or not np.isin(m, (0, 1)).all():
            raise ParameterError(f"agvd: expected a bool array, got dtype {m.dtype}")
        m = m.astype(bool)
    obs = np.asarray(obstacles)
    if obs.shape != m.shape or not np.issubdtype(obs.dtype, np.integer):
        raise ParameterError(f"obstacles: expected a (ny, nx) = {m.shape} integer label array, got "
                             f"shape {obs.shape}, dtype {obs.dtype}")
    return m.copy(), obs


def build_graph(agvd: np.ndarray, obstacles: np.ndarray, grid: Grid, *, clearance: ClearanceField | None = None,
                state: np.ndarray | None = None, clearance_margin_m: float = 0.0) -> nx.MultiGraph:
    """Build the roadmap graph of an AGVD cell set (see the module docstring).

    Parameters
    ----------
    agvd : (ny, nx) ndarray of bool
        The AGVD cells (an 8-connected set). Any cell set is accepted; occupied cells (which the
        ``"literal"`` wave may mark) give their edges a minimum clearance of 0, so the planner
        does not use those edges.
    obstacles : (ny, nx) ndarray of int
        Segmentation labels (0 free, ``1..N_O`` obstacles, -1 wall-attached cells); the
        clearances are measured to the cells with a non-zero label and to the grid frame.
    grid : Grid
        The grid of both arrays.
    clearance : ClearanceField, optional
        A precomputed field for the blocked cells (``obstacles != 0``, or ``state == 2`` too) on
        `grid`.
    state : (ny, nx) ndarray of int, optional
        The three-state map (0 free, 1 obstacle, 2 unknown; ``Segmentation.state``): unknown cells
        are blocked like occupied cells.
    clearance_margin_m : float, optional
        Metres (``>= 0``, default 0: the exact clearances of the map) subtracted from every
        reported clearance, clipped at 0, so that they are lower bounds (the pipeline passes
        ``sigma_eff``).

    Returns
    -------
    networkx.MultiGraph
        Nodes are ints ``0..V-1``; attributes as in the module docstring. Not pruned.

    Raises
    ------
    ParameterError
        Arrays of the wrong shape or dtype.
    """
    mask, obs = _check_inputs(agvd, obstacles, grid)
    st = check_state(state, obs.shape)
    margin = check_number(clearance_margin_m, "clearance_margin_m", low=0.0)
    blocked = blocked_cells(obs, st)
    field = clearance if clearance is not None else ClearanceField(blocked, grid)
    keep = thin_blocks(mask) if block_cells(mask).any() else mask
    cg = cell_graph(keep)
    node_of, node_cells = find_nodes(cg)
    sk = trace_chains(cg, node_of, node_cells)
    extras = assign_removed(mask, keep, cg, sk)
    g = assemble(cg, sk, extras, obs, grid, field, blocked=blocked)
    attach_clearance(g, field, margin=margin)
    if st is not None and (st == 2).any():
        g.graph["n_unknown"] = blocked_sites(obs, st == 2)[2]
    return normalise(g)


def assemble(cg: CellGraph, sk: Skeleton, extras: tuple[dict[int, list[list[int]]], dict[int, list[list[int]]]],
             obs: np.ndarray, grid: Grid, field: ClearanceField, *, blocked: np.ndarray | None = None
             ) -> nx.MultiGraph:
    """The graph of a skeleton: node positions and clearances, edge polylines and cells.

    A node sits at its representative cell (the member nearest the members' centroid); an edge's
    polyline runs from the representative of one end node through the chain to the other's,
    around the corners of blocked cells (:func:`_corner_free_polyline`; `blocked` defaults to
    ``obs != 0``). `extras` are the thinned cells of :func:`~._cells.assign_removed`. Edge
    lengths and clearances come later (:func:`attach_clearance`); node ``kind`` is empty until
    :func:`normalise`.
    """
    extra_node, extra_edge = extras
    cells = cg.cells
    xc, yc = grid.x_centers, grid.y_centers
    occupied = obs != 0 if blocked is None else blocked
    reps = [_representative(members, cells) for members in sk.node_cells]
    parents = [_bfs_parents(reps[k], set(members), cg.nbrs) for k, members in enumerate(sk.node_cells)]

    def inner_path(node: int, cell: int) -> list[int]:
        """Cells from the node's representative to `cell`, inside the node."""
        path = [cell]
        par = parents[node]
        while path[-1] != reps[node]:
            path.append(par[path[-1]])
        return path[::-1]

    def cell_list(ids: Iterable[int]) -> list[list[int]]:
        return [[int(cells[i, 0]), int(cells[i, 1])] for i in ids]

    g = nx.MultiGraph()
    g.graph.update(resolution=float(grid.resolution), origin=[float(v) for v in grid.origin],
                   shape=[int(grid.ny), int(grid.nx)], n_obstacles=int(max(0, obs.max(initial=0))), pruned_cells=[])
    for k, members in enumerate(sk.node_cells):
        x, y = float(xc[cells[reps[k], 1]]), float(yc[cells[reps[k], 0]])
        g.add_node(k, x=x, y=y, kind="", cells=cell_list(sorted(members)) + sorted(extra_node.get(k, [])),
                   clearance=float(field.at(x, y)))
    for e, ch in enumerate(sk.chains):
        ids = inner_path(ch.u, ch.cu) + ch.cells + inner_path(ch.v, ch.cv)[::-1]
        poly = _corner_free_polyline(cells[ids], occupied, xc, yc)
        g.add_edge(ch.u, ch.v, polyline=poly, polyline_from=ch.u, cells=cell_list(ch.cells) + extra_edge.get(e, []))
    return g


def normalise(g: nx.MultiGraph) -> nx.MultiGraph:
    """Last phase: dissolve nodes of degree 2 without a self-loop, set the kinds, renumber.

    `g` is edited in place; the returned graph is its renumbered copy (nodes ``0..V-1``).
    """
    for w in [w for w in g.nodes if dissolvable(g, w)]:
        if dissolvable(g, w):
            dissolve(g, w)
    set_kinds(g)
    return relabel(g)


def attach_clearance(g: nx.MultiGraph, field: ClearanceField, *, margin: float = 0.0) -> None:
    """Set every edge's ``length``, ``min_clearance``, ``mean_clearance`` and ``inv_clearance`` (in place).

    With ``margin > 0`` the clearances (and the nodes' ``clearance``) become ``max(c - margin, 0)``
    and the graph records ``clearance_margin_m``; ``inv_clearance`` keeps the exact clearance.
    """
    if margin > 0:
        _lower_bounds(g, field, margin)
        return
    keys = list(g.edges(keys=True))
    if not keys:
        return
    polys = [np.asarray(g.edges[e]["polyline"], dtype=np.float64) for e in keys]
    mins = field.polylines_min(polys)
    for e, poly, mn, (area, inv) in zip(keys, polys, mins, field.integrals_many(polys)):
        length = polyline_length(poly)
        d = g.edges[e]
        d["length"] = length
        d["min_clearance"] = float(mn)
        d["mean_clearance"] = float(area / length) if length > 0 else float(mn)
        d["inv_clearance"] = inv


def _lower_bounds(g: nx.MultiGraph, field: ClearanceField, margin: float) -> None:
    """:func:`attach_clearance` with every reported clearance lowered by `margin` (clipped at 0)."""
    attach_clearance(g, field)
    for _, d in g.nodes(data=True):
        d["clearance"] = max(float(d["clearance"]) - margin, 0.0)
    for _, _, d in g.edges(data=True):
        d["min_clearance"] = max(float(d["min_clearance"]) - margin, 0.0)
        d["mean_clearance"] = max(float(d["mean_clearance"]) - margin, 0.0)
    g.graph["clearance_margin_m"] = float(margin)


def _corner_free_polyline(path: np.ndarray, occupied: np.ndarray, xc: np.ndarray, yc: np.ndarray
                          ) -> list[list[float]]:
    """Cell centres along `path` ((n, 2) ``[iy, ix]``, consecutive cells 8-adjacent), in metres.

    A diagonal step whose straight segment would pass through the corner of an occupied cell
    (one of the two cells it passes between is occupied, the other free) goes through the free
    one's centre instead, so the polyline keeps a positive clearance (h/2 there). A step between
    two occupied cells (a zero-width gap) is left straight: its clearance is 0.
    """
    out = [[float(xc[path[0, 1]]), float(yc[path[0, 0]])]]
    for (y0, x0), (y1, x1) in zip(path[:-1].tolist(), path[1:].tolist()):
        if y0 != y1 and x0 != x1:
            a, b = occupied[y1, x0], occupied[y0, x1]
            if a != b:
                cy, cx = (y0, x1) if a else (y1, x0)
                out.append([float(xc[cx]), float(yc[cy])])
        out.append([float(xc[x1]), float(yc[y1])])
    return out


def _representative(members: list[int], cells: np.ndarray) -> int:
    """The member cell nearest the members' centroid (lowest index on ties)."""
    if len(members) == 1:
        return members[0]
    pts = cells[members].astype(np.float64)
    d = ((pts - pts.mean(axis=0)) ** 2).sum(axis=1)
    return members[int(np.argmin(d))]


def _bfs_parents(root: int, members: set[int], nbrs: list[list[int]]) -> dict[int, int]:
    par = {root: root}
    queue = deque([root])
    while queue:
        a = queue.popleft()
        for b in nbrs[a]:
            if b in members and b not in par:
                par[b] = a
                queue.append(b)
    return par
