"""The roadmap graph of an AGVD cell set: junctions and endpoints joined by chains of cells.

Construction (:func:`build_graph`)
----------------------------------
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
``pruned_cells`` (``[[iy, ix], ...]``, cells removed by :func:`~swarmtopo.topomap.prune`).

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

Clearance is defined in :mod:`swarmtopo.topomap._clearance`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

import networkx as nx
import numpy as np

from ..errors import ParameterError
from ..grid import Grid
from ._clearance import ClearanceField, polyline_length

__all__ = ["build_graph", "cycle_rank", "graph_cells", "edge_polyline", "betti_1"]

# 8-neighbourhood in the order E, NE, N, NW, W, SW, S, SE (dy, dx), y northwards.
_RING = ((0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1))


# --------------------------------------------------------------------------- topology helpers


def _simple_lut() -> np.ndarray:
    """(256,) bool: the centre of the 3x3 configuration (bit k = ring position k) is simple."""
    lut = np.zeros(256, dtype=bool)
    for cfg in range(256):
        fg = [k for k in range(8) if cfg >> k & 1]
        bg = [k for k in range(8) if not cfg >> k & 1]

        def comps(items: list[int], four: bool) -> list[set[int]]:
            left, out = set(items), []
            while left:
                stack = [left.pop()]
                comp = set(stack)
                while stack:
                    a = stack.pop()
                    ay, ax = _RING[a]
                    for b in list(left):
                        by, bx = _RING[b]
                        d = abs(ay - by) + abs(ax - bx) if four else max(abs(ay - by), abs(ax - bx))
                        if d == 1:
                            left.discard(b)
                            comp.add(b)
                            stack.append(b)
                out.append(comp)
            return out

        n_fg = len(comps(fg, four=False))
        n_bg = sum(1 for c in comps(bg, four=True) if any(k % 2 == 0 for k in c))
        lut[cfg] = n_fg == 1 and n_bg == 1
    return lut


_SIMPLE = _simple_lut()


def _config(m: np.ndarray, y: int, x: int) -> int:
    ny, nx = m.shape
    cfg = 0
    for k, (dy, dx) in enumerate(_RING):
        yy, xx = y + dy, x + dx
        if 0 <= yy < ny and 0 <= xx < nx and m[yy, xx]:
            cfg |= 1 << k
    return cfg


def _blocks(m: np.ndarray) -> np.ndarray:
    """(ny-1, nx-1) bool: the 2x2 window with lower-left cell (iy, ix) is full."""
    return m[:-1, :-1] & m[1:, :-1] & m[:-1, 1:] & m[1:, 1:]


def _block_cells(m: np.ndarray) -> np.ndarray:
    b = _blocks(m) if min(m.shape) > 1 else np.zeros((0, 0), bool)
    out = np.zeros_like(m)
    if b.size:
        out[:-1, :-1] |= b
        out[1:, :-1] |= b
        out[:-1, 1:] |= b
        out[1:, 1:] |= b
    return out


def _thin_blocks(mask: np.ndarray) -> np.ndarray:
    """Remove simple cells of full 2x2 blocks until none is left (topology preserved)."""
    m = mask.copy()
    changed = True
    while changed:
        changed = False
        for y, x in np.argwhere(_block_cells(m)):
            if not m[y, x]:
                continue
            # still in a full block?
            if not any(
                0 <= y + a < m.shape[0] and 0 <= x + b < m.shape[1] and 0 <= y + a + 1 < m.shape[0]
                and 0 <= x + b + 1 < m.shape[1] and m[y + a:y + a + 2, x + b:x + b + 2].all()
                for a in (-1, 0) for b in (-1, 0)
            ):
                continue
            if _SIMPLE[_config(m, y, x)]:
                m[y, x] = False
                changed = True
    return m


def _reduced_adjacency(m: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each of the 8 directions, (src mask, direction) pairs of reduced adjacency."""
    ny, nx = m.shape
    p = np.pad(m, 1)

    def sh(dy: int, dx: int) -> np.ndarray:
        return p[1 + dy:1 + dy + ny, 1 + dx:1 + dx + nx]

    out = []
    for dy, dx in _RING:
        adj = m & sh(dy, dx)
        if dy and dx:
            adj = adj & ~sh(dy, 0) & ~sh(0, dx)
        out.append((adj, (dy, dx)))
    return out


def betti_1(mask: np.ndarray) -> int:
    """First Betti number of a cell set (8-connected cells, 4-connected background).

    Computed as the cycle rank of the reduced adjacency graph minus the number of full 2x2
    blocks, an Euler-characteristic count independent of the hole labelling in
    :func:`swarmtopo.gvd.betti_numbers`.

    Parameters
    ----------
    mask : (ny, nx) ndarray of bool

    Returns
    -------
    int
    """
    from scipy import ndimage

    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ParameterError(f"mask: expected a 2-D array, got {m.ndim}-D")
    v = int(m.sum())
    e = sum(int(a.sum()) for a, _ in _reduced_adjacency(m)) // 2
    _, c = ndimage.label(m, structure=np.ones((3, 3), bool))
    q = int(_blocks(m).sum()) if min(m.shape) > 1 else 0
    return e - v + int(c) - q


# --------------------------------------------------------------------------- construction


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


def build_graph(agvd: np.ndarray, obstacles: np.ndarray, grid: Grid, *,
                clearance: ClearanceField | None = None) -> nx.MultiGraph:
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
        A precomputed field for ``obstacles != 0`` on `grid`.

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
    field = clearance if clearance is not None else ClearanceField(obs != 0, grid)
    keep = _thin_blocks(mask) if _block_cells(mask).any() else mask
    n_rows, n_cols = mask.shape
    cells = np.argwhere(keep)
    n = len(cells)
    idx = np.full(mask.shape, -1, dtype=np.int64)
    idx[cells[:, 0], cells[:, 1]] = np.arange(n)
    nbrs: list[list[int]] = [[] for _ in range(n)]
    for adj, (dy, dx) in _reduced_adjacency(keep):
        ys, xs = np.nonzero(adj)
        for a, b in zip(idx[ys, xs].tolist(), idx[ys + dy, xs + dx].tolist()):
            nbrs[a].append(b)
    deg = np.array([len(x) for x in nbrs], dtype=np.int64)
    in_block = _block_cells(keep)[cells[:, 0], cells[:, 1]] if n else np.zeros(0, bool)
    junction = (deg >= 3) | in_block

    node_of = np.full(n, -1, dtype=np.int64)
    node_cells: list[list[int]] = []

    def new_node(members: list[int]) -> None:
        node_of[members] = len(node_cells)
        node_cells.append(members)

    for c in range(n):
        if junction[c] and node_of[c] < 0:
            comp = _component(c, nbrs, lambda q: bool(junction[q]))
            for part in _split_cluster(comp, nbrs, cells):
                new_node(part)
        elif deg[c] <= 1 and not junction[c]:
            new_node([c])

    # ---- walk the chains
    edge_of = np.full(n, -1, dtype=np.int64)
    edges: list[tuple[int, int, int, list[int], int]] = []  # (node u, cell cu, node v, chain, cell cv)
    seen: set[tuple[int, int]] = set()

    def trace(c: int, d: int) -> None:
        chain: list[int] = []
        prev, cur = c, d
        while node_of[cur] < 0:
            chain.append(cur)
            a, b = nbrs[cur]
            prev, cur = cur, (b if a == prev else a)
        seen.add((c, d))
        seen.add((cur, prev))
        edge_of[chain] = len(edges)
        edges.append((int(node_of[c]), c, int(node_of[cur]), chain, cur))

    def trace_from(node: int) -> None:
        for c in node_cells[node]:
            for d in nbrs[c]:
                if node_of[d] != node and (c, d) not in seen:
                    trace(c, d)

    for node in range(len(node_cells)):
        trace_from(node)
    for c in range(n):  # pure cycles: only degree-2 cells left
        if node_of[c] < 0 and edge_of[c] < 0:
            new_node([c])
            trace_from(len(node_cells) - 1)

    # ---- geometry
    xc, yc = grid.x_centers, grid.y_centers
    occupied = obs != 0
    reps = [_representative(members, cells) for members in node_cells]
    parents = [_bfs_parents(reps[k], set(members), nbrs) for k, members in enumerate(node_cells)]

    def inner_path(node: int, cell: int) -> list[int]:
        """Cells from the node's representative to `cell`, inside the node."""
        path = [cell]
        par = parents[node]
        while path[-1] != reps[node]:
            path.append(par[path[-1]])
        return path[::-1]

    def cell_list(ids: Iterable[int]) -> list[list[int]]:
        return [[int(cells[i, 0]), int(cells[i, 1])] for i in ids]

    def centre(i: int) -> list[float]:
        return [float(xc[cells[i, 1]]), float(yc[cells[i, 0]])]

    # thinned cells go to the element of the nearest kept cell
    extra_node: dict[int, list[list[int]]] = {}
    extra_edge: dict[int, list[list[int]]] = {}
    removed = mask & ~keep
    if removed.any():
        for (ry, rx), owner in _nearest_kept(removed, keep, idx).items():
            tgt = extra_node if node_of[owner] >= 0 else extra_edge
            key = int(node_of[owner]) if node_of[owner] >= 0 else int(edge_of[owner])
            tgt.setdefault(key, []).append([ry, rx])

    g = nx.MultiGraph()
    g.graph.update(resolution=float(grid.resolution), origin=[float(v) for v in grid.origin],
                   shape=[int(n_rows), int(n_cols)], n_obstacles=int(max(0, obs.max(initial=0))), pruned_cells=[])
    for k, members in enumerate(node_cells):
        x, y = centre(reps[k])
        g.add_node(k, x=x, y=y, kind="", cells=cell_list(sorted(members)) + sorted(extra_node.get(k, [])),
                   clearance=float(field.at(x, y)))
    for e, (u, cu, v, chain, cv) in enumerate(edges):
        ids = inner_path(u, cu) + chain + inner_path(v, cv)[::-1]
        poly = _corner_free_polyline(cells[ids], occupied, xc, yc)
        g.add_edge(u, v, polyline=poly, polyline_from=u, cells=cell_list(chain) + extra_edge.get(e, []))
    _set_edge_geometry(g, field)
    for w in [w for w in g.nodes if _dissolvable(g, w)]:
        if _dissolvable(g, w):
            dissolve(g, w)
    set_kinds(g)
    return relabel(g)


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


def _component(start: int, nbrs: list[list[int]], member) -> list[int]:
    out, stack, seen = [], [start], {start}
    while stack:
        a = stack.pop()
        out.append(a)
        for b in nbrs[a]:
            if b not in seen and member(b):
                seen.add(b)
                stack.append(b)
    return sorted(out)


def _split_cluster(comp: list[int], nbrs: list[list[int]], cells: np.ndarray) -> list[list[int]]:
    """One part if the cluster is contractible, else one per cell / per group of 2x2 blocks."""
    members = set(comp)
    n_edges = sum(1 for a in comp for b in nbrs[a] if b in members) // 2
    ys, xs = cells[comp, 0], cells[comp, 1]
    cell_at = {(int(y), int(x)): c for c, y, x in zip(comp, ys, xs)}
    blocks = [(y, x) for (y, x) in cell_at if all((y + a, x + b) in cell_at for a in (0, 1) for b in (0, 1))]
    if n_edges - len(comp) + 1 - len(blocks) == 0:
        return [comp]
    parent = {c: c for c in comp}

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for y, x in blocks:
        root = find(cell_at[(y, x)])
        for a in (0, 1):
            for b in (0, 1):
                parent[find(cell_at[(y + a, x + b)])] = root
    groups: dict[int, list[int]] = {}
    for c in comp:
        groups.setdefault(find(c), []).append(c)
    return [sorted(v) for v in groups.values()]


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


def _nearest_kept(removed: np.ndarray, keep: np.ndarray, idx: np.ndarray) -> dict[tuple[int, int], int]:
    """Map each removed cell to the kept cell reached first by an 8-connected BFS in the mask."""
    owner: dict[tuple[int, int], int] = {}
    queue = deque((int(y), int(x), int(idx[y, x])) for y, x in np.argwhere(keep))
    ny, nx = keep.shape
    while queue:
        y, x, o = queue.popleft()
        for dy, dx in _RING:
            yy, xx = y + dy, x + dx
            if 0 <= yy < ny and 0 <= xx < nx and removed[yy, xx] and (yy, xx) not in owner:
                owner[(yy, xx)] = o
                queue.append((yy, xx, o))
    return owner


# --------------------------------------------------------------------------- graph editing


def edge_polyline(g: nx.MultiGraph, u: int, v: int, key: int) -> list[list[float]]:
    """The polyline of edge ``(u, v, key)`` oriented from `u` to `v` (``[[x, y], ...]``, m)."""
    d = g.edges[u, v, key]
    poly = d["polyline"]
    return list(poly) if d["polyline_from"] == u else list(poly[::-1])


def _set_edge_geometry(g: nx.MultiGraph, field: ClearanceField) -> None:
    keys = list(g.edges(keys=True))
    if not keys:
        return
    polys = [np.asarray(g.edges[e]["polyline"], dtype=np.float64) for e in keys]
    mins = field.polylines_min(polys)
    for e, poly, mn in zip(keys, polys, mins):
        length = polyline_length(poly)
        area, inv = field.integrals(poly)
        d = g.edges[e]
        d["length"] = length
        d["min_clearance"] = float(mn)
        d["mean_clearance"] = float(area / length) if length > 0 else float(mn)
        d["inv_clearance"] = inv


def _dissolvable(g: nx.MultiGraph, w: int) -> bool:
    """A node with exactly two edge ends, on two different edges (no self-loop)."""
    return g.degree(w) == 2 and not g.has_edge(w, w)


def dissolve(g: nx.MultiGraph, w: int) -> None:
    """Replace the two edges ``a - w - b`` by one edge ``a - b`` (in place)."""
    (_, a, ka), (_, b, kb) = list(g.edges(w, keys=True))
    d1, d2 = g.edges[w, a, ka], g.edges[w, b, kb]
    p1 = edge_polyline(g, a, w, ka)
    p2 = edge_polyline(g, w, b, kb)
    l1, l2 = d1["length"], d2["length"]
    length = l1 + l2
    cells = list(d1["cells"] if d1["polyline_from"] == a else d1["cells"][::-1])
    cells += list(g.nodes[w]["cells"])
    cells += list(d2["cells"] if d2["polyline_from"] == w else d2["cells"][::-1])
    merged = dict(
        polyline=p1 + p2[1:], polyline_from=a, cells=cells, length=length,
        min_clearance=min(d1["min_clearance"], d2["min_clearance"]),
        mean_clearance=(d1["mean_clearance"] * l1 + d2["mean_clearance"] * l2) / length if length > 0
        else min(d1["mean_clearance"], d2["mean_clearance"]),
        inv_clearance=d1["inv_clearance"] + d2["inv_clearance"],
    )
    g.remove_node(w)
    g.add_edge(a, b, **merged)


def set_kinds(g: nx.MultiGraph) -> None:
    """Set node attribute ``kind`` from the degrees (in place)."""
    for w in g.nodes:
        deg = g.degree(w)
        g.nodes[w]["kind"] = ("isolated" if deg == 0 else "endpoint" if deg == 1
                              else "cycle" if deg == 2 else "junction")


def relabel(g: nx.MultiGraph) -> nx.MultiGraph:
    """A copy with nodes renumbered ``0..V-1`` in their current order (keys renumbered too)."""
    new = {w: i for i, w in enumerate(sorted(g.nodes))}
    out = nx.MultiGraph()
    out.graph.update(g.graph)
    for w in sorted(g.nodes):
        out.add_node(new[w], **g.nodes[w])
    for u, v, d in sorted(g.edges(data=True), key=lambda e: (min(new[e[0]], new[e[1]]), max(new[e[0]], new[e[1]]),
                                                            e[2]["polyline"][1], e[2]["polyline"][-2])):
        dd = dict(d)
        dd["polyline_from"] = new[d["polyline_from"]]
        a, b = sorted((new[u], new[v]))
        out.add_edge(a, b, **dd)
    return out


# --------------------------------------------------------------------------- invariants


def cycle_rank(g: nx.MultiGraph) -> int:
    """``E - V + C`` of a (multi)graph: parallel edges and self-loops count."""
    return g.number_of_edges() - g.number_of_nodes() + nx.number_connected_components(g)


def graph_cells(g: nx.MultiGraph, *, include_pruned: bool = False) -> list[tuple[int, int]]:
    """Every ``(iy, ix)`` cell listed by a node or an edge (with repetitions, if any)."""
    out: list[tuple[int, int]] = []
    for _, d in g.nodes(data=True):
        out += [(int(c[0]), int(c[1])) for c in d["cells"]]
    for _, _, d in g.edges(data=True):
        out += [(int(c[0]), int(c[1])) for c in d["cells"]]
    if include_pruned:
        out += [(int(c[0]), int(c[1])) for c in g.graph.get("pruned_cells", [])]
    return out
