"""The first phases of :func:`~swarmtopo.topomap.build_graph`, on cells: thinning, adjacency,
nodes and chains.

Each phase is a plain function of explicit data (see :mod:`swarmtopo.topomap._graph` for the
construction as a whole):

1. :func:`thin_blocks` removes the simple cells of full 2x2 blocks;
2. :func:`cell_graph` builds the reduced adjacency of the kept cells (a :class:`CellGraph`);
3. :func:`find_nodes` groups junction cells into nodes and makes endpoints nodes;
4. :func:`trace_chains` walks the chains of degree-2 cells between nodes (the future edges), with
   one node and one self-loop for every pure cycle (a :class:`Skeleton`);
5. :func:`assign_removed` hands each thinned cell to the element of the nearest kept cell.

Cells are numbered ``0..n-1`` in row-major order of the kept mask (``CellGraph.cells``).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._digital import RING, simple_point_lut

__all__ = ["CellGraph", "Chain", "Skeleton", "assign_removed", "block_cells", "blocks", "cell_graph", "find_nodes",
           "thin_blocks", "trace_chains"]


# --------------------------------------------------------------------------- topology helpers


def _config(m: np.ndarray, y: int, x: int) -> int:
    """Configuration index of the 3x3 neighbourhood of ``(y, x)``: bit ``k`` is ``RING[k]``."""
    ny, nx = m.shape
    cfg = 0
    for k, (dy, dx) in enumerate(RING):
        yy, xx = y + dy, x + dx
        if 0 <= yy < ny and 0 <= xx < nx and m[yy, xx]:
            cfg |= 1 << k
    return cfg


def blocks(m: np.ndarray) -> np.ndarray:
    """(ny-1, nx-1) bool: the 2x2 window with lower-left cell (iy, ix) is full."""
    out: np.ndarray = m[:-1, :-1] & m[1:, :-1] & m[:-1, 1:] & m[1:, 1:]
    return out


def block_cells(m: np.ndarray) -> np.ndarray:
    """(ny, nx) bool: the cells of `m` that lie in a full 2x2 block."""
    b = blocks(m) if min(m.shape) > 1 else np.zeros((0, 0), bool)
    out = np.zeros_like(m)
    if b.size:
        out[:-1, :-1] |= b
        out[1:, :-1] |= b
        out[:-1, 1:] |= b
        out[1:, 1:] |= b
    return out


def thin_blocks(mask: np.ndarray) -> np.ndarray:
    """Phase 1: remove simple cells of full 2x2 blocks until none is left (topology preserved).

    Parameters
    ----------
    mask : (ny, nx) ndarray of bool

    Returns
    -------
    (ny, nx) ndarray of bool
        A new mask, a subset of `mask` with the same Betti numbers.
    """
    simple = simple_point_lut()
    m = mask.copy()
    changed = True
    while changed:
        changed = False
        for y, x in np.argwhere(block_cells(m)):
            if not m[y, x]:
                continue
            # still in a full block?
            if not any(
                0 <= y + a < m.shape[0] and 0 <= x + b < m.shape[1] and 0 <= y + a + 1 < m.shape[0]
                and 0 <= x + b + 1 < m.shape[1] and m[y + a:y + a + 2, x + b:x + b + 2].all()
                for a in (-1, 0) for b in (-1, 0)
            ):
                continue
            if simple[_config(m, y, x)]:
                m[y, x] = False
                changed = True
    return m


# --------------------------------------------------------------------------- phase 2: cell graph


@dataclass(frozen=True, eq=False)
class CellGraph:
    """The reduced adjacency graph of a (thinned) cell set.

    Attributes
    ----------
    cells : (n, 2) ndarray of int64
        ``[iy, ix]`` of cell ``i``, row-major order.
    index : (ny, nx) ndarray of int64
        Cell id of each grid cell, -1 outside the set.
    nbrs : list of list of int
        Reduced neighbours of each cell, in ``RING`` order of directions.
    degree : (n,) ndarray of int64
    junction : (n,) ndarray of bool
        Three or more neighbours, or in a full 2x2 block.
    """

    cells: np.ndarray
    index: np.ndarray
    nbrs: list[list[int]]
    degree: np.ndarray
    junction: np.ndarray

    @property
    def n(self) -> int:
        """Number of cells."""
        return len(self.cells)


def cell_graph(keep: np.ndarray) -> CellGraph:
    """Phase 2: the reduced adjacency of the cells of `keep` ((ny, nx) bool)."""
    cells = np.argwhere(keep)
    n = len(cells)
    idx = np.full(keep.shape, -1, dtype=np.int64)
    idx[cells[:, 0], cells[:, 1]] = np.arange(n)
    nbrs: list[list[int]] = [[] for _ in range(n)]
    # reduced neighbours: 4-neighbours, and diagonal neighbours sharing no 4-neighbour in the set,
    # read from the cells' own neighbourhoods (direction by direction, cells in row-major order)
    pad = np.pad(idx, 1, constant_values=-1)
    ys, xs = cells[:, 0] + 1, cells[:, 1] + 1
    near = {d: pad[ys + d[0], xs + d[1]] for d in RING}
    for dy, dx in RING:
        j = near[(dy, dx)]
        ok = j >= 0
        if dy and dx:
            ok &= (near[(dy, 0)] < 0) & (near[(0, dx)] < 0)
        for a, b in zip(np.flatnonzero(ok).tolist(), j[ok].tolist()):
            nbrs[a].append(b)
    deg = np.array([len(x) for x in nbrs], dtype=np.int64)
    in_block = block_cells(keep)[cells[:, 0], cells[:, 1]] if n else np.zeros(0, bool)
    return CellGraph(cells, idx, nbrs, deg, (deg >= 3) | in_block)


# --------------------------------------------------------------------------- phase 3: nodes


def find_nodes(cg: CellGraph) -> tuple[np.ndarray, list[list[int]]]:
    """Phase 3: the nodes of the cell graph.

    Junction cells are grouped into clusters of adjacent junction cells; a contractible cluster
    is one node, one surrounding a hole is split (:func:`_split_cluster`). Every endpoint
    (at most one neighbour, not a junction) is a node.

    Returns
    -------
    node_of : (n,) ndarray of int64
        Node id of each cell, -1 for the cells of chains.
    node_cells : list of list of int
        The cells of each node, sorted.
    """
    node_of = np.full(cg.n, -1, dtype=np.int64)
    node_cells: list[list[int]] = []
    for c in range(cg.n):
        if cg.junction[c] and node_of[c] < 0:
            comp = _component(c, cg.nbrs, lambda q: bool(cg.junction[q]))
            for part in _split_cluster(comp, cg.nbrs, cg.cells):
                node_of[part] = len(node_cells)
                node_cells.append(part)
        elif cg.degree[c] <= 1 and not cg.junction[c]:
            node_of[c] = len(node_cells)
            node_cells.append([c])
    return node_of, node_cells


def _component(start: int, nbrs: list[list[int]], member: Callable[[int], bool]) -> list[int]:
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
    blocks_ = [(y, x) for (y, x) in cell_at if all((y + a, x + b) in cell_at for a in (0, 1) for b in (0, 1))]
    if n_edges - len(comp) + 1 - len(blocks_) == 0:
        return [comp]
    parent = {c: c for c in comp}

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for y, x in blocks_:
        root = find(cell_at[(y, x)])
        for a in (0, 1):
            for b in (0, 1):
                parent[find(cell_at[(y + a, x + b)])] = root
    groups: dict[int, list[int]] = {}
    for c in comp:
        groups.setdefault(find(c), []).append(c)
    return [sorted(v) for v in groups.values()]


# --------------------------------------------------------------------------- phase 4: chains


class Chain(NamedTuple):
    """A walk between two node cells: the future edge ``u - v``."""

    u: int  #: start node
    cu: int  #: the cell of `u` the walk leaves from
    v: int  #: end node
    cells: list[int]  #: the chain's own cells (degree 2), in order from `cu`
    cv: int  #: the cell of `v` the walk arrives at


@dataclass(frozen=True, eq=False)
class Skeleton:
    """Nodes and chains of a cell graph: every cell is on exactly one node or chain.

    Attributes
    ----------
    node_of : (n,) ndarray of int64
        Node id of each cell, -1 on chain cells.
    node_cells : list of list of int
    edge_of : (n,) ndarray of int64
        Chain id of each chain cell, -1 on node cells.
    chains : list of Chain
    """

    node_of: np.ndarray
    node_cells: list[list[int]]
    edge_of: np.ndarray
    chains: list[Chain]


def trace_chains(cg: CellGraph, node_of: np.ndarray, node_cells: list[list[int]]) -> Skeleton:
    """Phase 4: walk from every node cell along the degree-2 cells until a node cell is reached.

    Each walk is a chain (a self-loop when it comes back to its own node). A component made of
    degree-2 cells only (a pure cycle) gets a node at its lowest-index cell and one self-loop.
    The inputs are not modified.
    """
    nodes = node_of.tolist()  # a list: the walks read it cell by cell
    node_cells = [list(m) for m in node_cells]
    edge_of = np.full(cg.n, -1, dtype=np.int64)
    chains: list[Chain] = []
    seen: set[tuple[int, int]] = set()

    def trace_from(node: int) -> None:
        for c in node_cells[node]:
            for d in cg.nbrs[c]:
                if nodes[d] != node and (c, d) not in seen:
                    chain, prev, cur = _walk(cg.nbrs, nodes, c, d)
                    seen.add((c, d))
                    seen.add((cur, prev))
                    edge_of[chain] = len(chains)
                    chains.append(Chain(nodes[c], c, nodes[cur], chain, cur))

    for node in range(len(node_cells)):
        trace_from(node)
    for c in np.flatnonzero((node_of < 0) & (edge_of < 0)).tolist():  # pure cycles: only degree-2 cells left
        if nodes[c] < 0 and edge_of[c] < 0:
            nodes[c] = len(node_cells)
            node_cells.append([c])
            trace_from(len(node_cells) - 1)
    return Skeleton(np.asarray(nodes, dtype=np.int64), node_cells, edge_of, chains)


def _walk(nbrs: list[list[int]], node_of: list[int], c: int, d: int) -> tuple[list[int], int, int]:
    """Chain cells from node cell `c` through `d` up to a node cell; returns (chain, prev, end)."""
    chain: list[int] = []
    prev, cur = c, d
    while node_of[cur] < 0:
        chain.append(cur)
        a, b = nbrs[cur]
        prev, cur = cur, (b if a == prev else a)
    return chain, prev, cur


# --------------------------------------------------------------------------- phase 5: thinned cells


def assign_removed(mask: np.ndarray, keep: np.ndarray, cg: CellGraph, sk: Skeleton
                   ) -> tuple[dict[int, list[list[int]]], dict[int, list[list[int]]]]:
    """Phase 5: hand the cells thinned away (``mask & ~keep``) to the nearest kept cell's element.

    Returns
    -------
    extra_node, extra_edge : dict of int to list of [iy, ix]
        The thinned cells given to each node id and to each chain id.
    """
    extra_node: dict[int, list[list[int]]] = {}
    extra_edge: dict[int, list[list[int]]] = {}
    removed = mask & ~keep
    if removed.any():
        for (ry, rx), owner in _nearest_kept(removed, keep, cg.index).items():
            tgt = extra_node if sk.node_of[owner] >= 0 else extra_edge
            key = int(sk.node_of[owner]) if sk.node_of[owner] >= 0 else int(sk.edge_of[owner])
            tgt.setdefault(key, []).append([ry, rx])
    return extra_node, extra_edge


def _nearest_kept(removed: np.ndarray, keep: np.ndarray, idx: np.ndarray) -> dict[tuple[int, int], int]:
    """Map each removed cell to the kept cell reached first by an 8-connected BFS in the mask."""
    owner: dict[tuple[int, int], int] = {}
    queue = deque((int(y), int(x), int(idx[y, x])) for y, x in np.argwhere(keep))
    ny, nx = keep.shape
    while queue:
        y, x, o = queue.popleft()
        for dy, dx in RING:
            yy, xx = y + dy, x + dx
            if 0 <= yy < ny and 0 <= xx < nx and removed[yy, xx] and (yy, xx) not in owner:
                owner[(yy, xx)] = o
                queue.append((yy, xx, o))
    return owner
