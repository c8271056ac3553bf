"""The phases of build_graph one by one, on hand-made and random cell sets.

Each phase is checked against invariants computed here: node degrees, every cell on exactly one
node or chain, and the cycle rank against the independent Euler-characteristic b1 of
tests/_reference/digital.py.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from _reference.digital import betti_1, reduced_edges, reduced_neighbours
from swarmtopo.grid import Grid
from swarmtopo.topomap import ClearanceField, cycle_rank, graph_cells
from swarmtopo.topomap._cells import assign_removed, block_cells, cell_graph, find_nodes, thin_blocks, trace_chains
from swarmtopo.topomap._graph import assemble, attach_clearance, normalise

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
SQUARE = np.ones((3, 3), bool)


@st.composite
def masks(draw, max_side: int = 12):
    ny = draw(st.integers(1, max_side))
    nx_ = draw(st.integers(1, max_side))
    density = draw(st.floats(0.2, 0.8))
    seed = draw(st.integers(0, 2**31 - 1))
    return np.random.default_rng(seed).random((ny, nx_)) < density


def _b0(m: np.ndarray) -> int:
    return int(ndimage.label(m, structure=SQUARE)[1])


def _skeleton(m: np.ndarray):
    keep = thin_blocks(m) if block_cells(m).any() else m
    cg = cell_graph(keep)
    node_of, node_cells = find_nodes(cg)
    return keep, cg, trace_chains(cg, node_of, node_cells)


def _chain_multigraph(sk) -> nx.MultiGraph:
    g = nx.MultiGraph()
    g.add_nodes_from(range(len(sk.node_cells)))
    for ch in sk.chains:
        g.add_edge(ch.u, ch.v)
    return g


@SETTINGS
@given(masks())
def test_thin_blocks_keeps_a_subset_with_the_same_topology(m):
    keep = thin_blocks(m)
    assert not (keep & ~m).any()
    assert betti_1(keep) == betti_1(m) and _b0(keep) == _b0(m)
    # idempotent: nothing simple is left in a full block
    np.testing.assert_array_equal(thin_blocks(keep), keep)


def test_thin_blocks_thins_a_thick_bar():
    m = np.ones((3, 7), bool)
    keep = thin_blocks(m)
    assert keep.sum() < m.sum() and not block_cells(keep).any()
    assert betti_1(keep) == 0 and _b0(keep) == 1


@SETTINGS
@given(masks())
def test_cell_graph_is_the_reduced_adjacency(m):
    cg = cell_graph(m)
    assert cg.n == int(m.sum())
    assert [tuple(c) for c in cg.cells.tolist()] == [tuple(c) for c in np.argwhere(m).tolist()]  # row-major
    for a, nb in enumerate(cg.nbrs):
        assert len(set(nb)) == len(nb) == cg.degree[a]
        for b in nb:
            assert a in cg.nbrs[b]  # symmetric
            (ay, ax), (by, bx) = cg.cells[a], cg.cells[b]
            assert max(abs(ay - by), abs(ax - bx)) == 1
    assert sum(len(nb) for nb in cg.nbrs) == 2 * reduced_edges(m)
    assert cg.nbrs == reduced_neighbours(m)  # the same lists in the same order as whole-grid masks
    in_block = block_cells(m)[m]
    np.testing.assert_array_equal(cg.junction, (cg.degree >= 3) | in_block)


@SETTINGS
@given(masks())
def test_find_nodes_partitions_junctions_and_endpoints(m):
    cg = cell_graph(thin_blocks(m))
    node_of, node_cells = find_nodes(cg)
    members = [c for cells in node_cells for c in cells]
    assert len(members) == len(set(members))
    for k, cells in enumerate(node_cells):
        assert cells == sorted(cells) and (node_of[cells] == k).all()
    in_node = node_of >= 0
    assert in_node.sum() == len(members)
    # every junction cell is in a node, every endpoint is a node of its own, nothing else is
    assert in_node[cg.junction].all()
    ends = (cg.degree <= 1) & ~cg.junction
    for c in np.flatnonzero(ends):
        assert node_cells[node_of[c]] == [c]
    assert not in_node[~cg.junction & ~ends].any()
    # a node's cells are connected
    for cells in node_cells:
        sub = nx.Graph()
        sub.add_nodes_from(cells)
        sub.add_edges_from((a, b) for a in cells for b in cg.nbrs[a] if b in set(cells))
        assert nx.is_connected(sub)


@SETTINGS
@given(masks())
def test_trace_chains_covers_every_cell_once_with_the_right_cycle_rank(m):
    keep, cg, sk = _skeleton(m)
    # every cell is on exactly one node or chain
    assert ((sk.node_of >= 0) != (sk.edge_of >= 0)).all()
    for e, ch in enumerate(sk.chains):
        assert (sk.edge_of[ch.cells] == e).all()
        assert all(cg.degree[c] == 2 for c in ch.cells)
        assert sk.node_of[ch.cu] == ch.u and sk.node_of[ch.cv] == ch.v
        walk = [ch.cu, *ch.cells, ch.cv]
        assert all(b in cg.nbrs[a] for a, b in zip(walk, walk[1:]))
    assert sum(len(ch.cells) for ch in sk.chains) == int((sk.edge_of >= 0).sum())
    g = _chain_multigraph(sk)
    assert cycle_rank(g) == betti_1(m)
    assert nx.number_connected_components(g) == _b0(m)


def test_trace_chains_gives_a_pure_cycle_one_node_and_a_self_loop():
    m = np.zeros((5, 5), bool)
    m[1, 1:4] = m[3, 1:4] = m[1:4, 1] = m[1:4, 3] = True
    _, cg, sk = _skeleton(m)
    assert len(sk.node_cells) == 1 and sk.node_cells[0] == [0]  # the lowest-index cell
    (ch,) = sk.chains
    assert ch.u == ch.v == 0 and len(ch.cells) == 7


@SETTINGS
@given(masks())
def test_assign_removed_hands_each_thinned_cell_to_one_element(m):
    keep, cg, sk = _skeleton(m)
    extra_node, extra_edge = assign_removed(m, keep, cg, sk)
    assert set(extra_node) <= set(range(len(sk.node_cells)))
    assert set(extra_edge) <= set(range(len(sk.chains)))
    given_ = [tuple(c) for cells in (*extra_node.values(), *extra_edge.values()) for c in cells]
    assert len(given_) == len(set(given_))
    assert set(given_) == {tuple(c) for c in np.argwhere(m & ~keep).tolist()}


def _assembled(m: np.ndarray, obs: np.ndarray | None = None):
    grid = Grid(0.1, (1.0, -2.0), m.shape)
    obs = np.zeros(m.shape, np.int32) if obs is None else obs
    keep, cg, sk = _skeleton(m)
    field = ClearanceField(obs != 0, grid)
    g = assemble(cg, sk, assign_removed(m, keep, cg, sk), obs, grid, field)
    return grid, field, sk, g


@SETTINGS
@given(masks())
def test_assemble_places_nodes_on_their_cells_and_joins_them_by_polylines(m):
    grid, field, sk, g = _assembled(m)
    assert g.number_of_nodes() == len(sk.node_cells) and g.number_of_edges() == len(sk.chains)
    cells = graph_cells(g)
    assert len(cells) == len(set(cells)) and set(cells) == {tuple(c) for c in np.argwhere(m).tolist()}
    for _w, d in g.nodes(data=True):
        assert [d["x"], d["y"]] in [[grid.x_centers[ix], grid.y_centers[iy]] for iy, ix in d["cells"]]
        assert d["clearance"] == field.at(d["x"], d["y"])
    for u, v, d in g.edges(data=True):
        poly = d["polyline"]
        a, b = (u, v) if d["polyline_from"] == u else (v, u)
        assert poly[0] == [g.nodes[a]["x"], g.nodes[a]["y"]] and poly[-1] == [g.nodes[b]["x"], g.nodes[b]["y"]]
        steps = np.abs(np.diff(np.asarray(poly), axis=0)) / grid.resolution
        assert (steps.max(axis=1) < 1 + 1e-9).all()  # 8-neighbour steps between cell centres
    assert cycle_rank(g) == betti_1(m)


@SETTINGS
@given(masks(max_side=9))
def test_attach_clearance_sets_the_edge_geometry(m):
    obs = np.zeros(m.shape, np.int32)
    obs[0, 0] = 0 if m[0, 0] else -1
    grid, field, _, g = _assembled(m, obs)
    attach_clearance(g, field)
    for _, _, d in g.edges(data=True):
        p = np.asarray(d["polyline"])
        assert d["length"] == pytest.approx(float(np.hypot(*np.diff(p, axis=0).T).sum()), abs=1e-12)
        assert d["min_clearance"] == field.polyline_min(p)
        c = field.at(p[:, 0], p[:, 1])
        assert d["min_clearance"] <= c.min() + 1e-12
        if d["length"] > 0:
            assert d["min_clearance"] - 1e-12 <= d["mean_clearance"] <= c.max() + grid.resolution
        assert d["inv_clearance"] >= 0 and math.isfinite(d["inv_clearance"])


@SETTINGS
@given(masks())
def test_normalise_leaves_junctions_endpoints_and_cycle_nodes(m):
    _, field, _, g = _assembled(m)
    attach_clearance(g, field)
    rank, comps, cells = cycle_rank(g), nx.number_connected_components(g), sorted(graph_cells(g))
    out = normalise(g)
    assert sorted(out.nodes) == list(range(out.number_of_nodes()))
    assert cycle_rank(out) == rank == betti_1(m)
    assert nx.number_connected_components(out) == comps
    assert sorted(graph_cells(out)) == cells
    for w, d in out.nodes(data=True):
        deg = out.degree(w)
        assert deg != 2 or out.has_edge(w, w)  # degree 2 only for the node of a pure cycle
        assert d["kind"] == {0: "isolated", 1: "endpoint", 2: "cycle"}.get(deg, "junction")
    for u, v, d in out.edges(data=True):
        assert d["polyline_from"] in (u, v)
