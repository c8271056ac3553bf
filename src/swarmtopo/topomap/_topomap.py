"""The :class:`TopoMap`: a roadmap graph together with the map it was built on."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np

from ..errors import ParameterError
from ..grid import Grid
from ..gvd import blocked_sites
from ..outputs import load_maps, load_summary
from ._clearance import ClearanceField
from ._export import FILE_NAMES, obstacle_polygons, read_graph, write_graph_files
from ._graph import blocked_cells, build_graph, check_state
from ._homotopy import Rays, obstacle_rays
from ._plan import Connect, PlanResult, plan_paths
from ._prune import prune as prune_graph
from ._prune import restrict_clearance
from ._roadmap import FreeSpace, Roadmap, margin_cost

if TYPE_CHECKING:  # pragma: no cover
    from ..pipeline import MapResult

__all__ = ["TopoMap", "write_topomap"]


class TopoMap:
    """A topological map: the roadmap graph of an AGVD and the occupancy map it was built on.

    Parameters
    ----------
    graph : networkx.MultiGraph
        Roadmap graph (see :func:`~swarmtopo.topomap.build_graph`).
    grid : Grid
    obstacles : (ny, nx) ndarray of int
        Segmentation labels (0 free, ``1..N_O`` obstacles, -1 wall-attached cells).
    p_free : (ny, nx) ndarray of float64, optional
        Probability that each cell is free (default: 1 on free cells, 0 elsewhere).
    agvd : (ny, nx) ndarray of bool, optional
        The AGVD cells, when known.
    state : (ny, nx) ndarray of int, optional
        The three-state map (0 free, 1 obstacle, 2 unknown); default 1 where ``obstacles != 0``,
        else 0. Unknown cells are blocked for planning (like obstacles, with their own homotopy
        rays) and a start or goal in one is refused.

    Attributes
    ----------
    graph : networkx.MultiGraph
    grid : Grid
    obstacles : (ny, nx) ndarray of int32 (read-only)
    p_free : (ny, nx) ndarray of float64 (read-only)
    agvd : (ny, nx) ndarray of bool or None (read-only)
    state : (ny, nx) ndarray of int8 (read-only)

    Examples
    --------
    >>> from swarmtopo.domain import load_domain, rasterize
    >>> from swarmtopo.pipeline import build_from_occupancy
    >>> d = load_domain("square-1")
    >>> tm = TopoMap.from_result(build_from_occupancy(rasterize(d, 0.02), domain=d))
    >>> res = tm.plan((0.2, 0.2), (1.8, 1.8), k=2)
    >>> len(res.paths), res.paths[0].min_clearance > 0
    (2, True)
    """

    def __init__(self, graph: nx.MultiGraph, *, grid: Grid, obstacles: np.ndarray, p_free: np.ndarray | None = None,
                 agvd: np.ndarray | None = None, state: np.ndarray | None = None) -> None:
        if not isinstance(graph, nx.MultiGraph) or graph.is_directed():
            raise ParameterError(f"graph: expected an undirected networkx.MultiGraph, got {type(graph).__name__}")
        if not isinstance(grid, Grid):
            raise ParameterError(f"grid: expected a swarmtopo.grid.Grid, got {type(grid).__name__}")
        obs = np.asarray(obstacles)
        if obs.shape != tuple(grid.shape) or not np.issubdtype(obs.dtype, np.integer):
            raise ParameterError(f"obstacles: expected a (ny, nx) = {tuple(grid.shape)} integer array, got shape "
                                 f"{obs.shape}, dtype {obs.dtype}")
        obs = obs.astype(np.int32, copy=True)
        pf = np.where(obs != 0, 0.0, 1.0) if p_free is None else np.array(p_free, dtype=np.float64)
        if pf.shape != obs.shape:
            raise ParameterError(f"p_free: expected shape {obs.shape}, got {pf.shape}")
        ag = None if agvd is None else np.array(agvd, dtype=bool)
        if ag is not None and ag.shape != obs.shape:
            raise ParameterError(f"agvd: expected shape {obs.shape}, got {ag.shape}")
        st = check_state(state, obs.shape)
        st = (obs != 0).astype(np.int8) if st is None else st
        for a in (obs, pf, ag, st):
            if a is not None:
                a.setflags(write=False)
        self.graph = graph
        self.grid = grid
        self.obstacles = obs
        self.p_free = pf
        self.agvd = ag
        self.state = st
        self._field: ClearanceField | None = None
        self._free: FreeSpace | None = None
        self._safe: FreeSpace | None = None
        self._rays: Rays | None = None
        self._roadmaps: dict[float, Roadmap] = {}

    # ------------------------------------------------------------------ constructors

    @classmethod
    def from_arrays(cls, agvd: np.ndarray, obstacles: np.ndarray, grid: Grid, *, p_free: np.ndarray | None = None,
                    prune: bool = True, min_length: float = 0.0, state: np.ndarray | None = None,
                    clearance_margin_m: float = 0.0, robot_radius: float = 0.0) -> TopoMap:
        """Build the roadmap of an AGVD cell set.

        Parameters
        ----------
        agvd : (ny, nx) ndarray of bool
        obstacles : (ny, nx) ndarray of int
            Segmentation labels.
        grid : Grid
        p_free : (ny, nx) ndarray of float64, optional
        prune : bool, optional
            Remove the corner spurs (and spurs shorter than `min_length`), default True.
        min_length : float, optional
            Metres (default 0).
        state : (ny, nx) ndarray of int, optional
            The three-state map; unknown cells (2) are blocked.
        clearance_margin_m : float, optional
            Subtracted from the graph's reported clearances (see
            :func:`~swarmtopo.topomap.build_graph`); default 0.
        robot_radius : float, optional
            Metres (default 0): edges whose minimum clearance is below it are dropped
            (:func:`~swarmtopo.topomap._prune.restrict_clearance`), so planning and the exported
            graph only offer what a robot of that radius fits through.

        Returns
        -------
        TopoMap
        """
        st = check_state(state, np.shape(obstacles))
        field = ClearanceField(blocked_cells(np.asarray(obstacles), st), grid)
        g = build_graph(agvd, obstacles, grid, clearance=field, state=st, clearance_margin_m=clearance_margin_m)
        if prune:
            g = prune_graph(g, min_length=min_length)
        if robot_radius > 0:
            g = restrict_clearance(g, robot_radius)
        tm = cls(g, grid=grid, obstacles=obstacles, p_free=p_free, agvd=agvd, state=st)
        tm._field = field
        return tm

    @classmethod
    def from_result(cls, result: MapResult, *, prune: bool = True, min_length: float = 0.0,
                    clearance_margin_m: float | None = None) -> TopoMap:
        """The roadmap of a :class:`~swarmtopo.pipeline.MapResult` (see :meth:`from_arrays`).

        The segmentation's ``state`` is used, so unknown cells are blocked, and the build's
        ``robot_radius`` (``result.params.gvd.robot_radius``) drops the edges too narrow for it.
        `clearance_margin_m` defaults to the build's own (``result.clearance_margin_m``: ``sigma_eff``
        for an evidence build, whose AGVD keeps only cells clear of it, 0 otherwise), so the
        reported clearances are lower bounds and the corner spurs, whose tips then clear the walls
        by about half a cell beyond the margin, are still recognised and pruned.
        """
        margin = result.clearance_margin_m if clearance_margin_m is None else clearance_margin_m
        return cls.from_arrays(result.agvd.mask, result.segmentation.labels, result.grid, p_free=result.p_free,
                               prune=prune, min_length=min_length, state=result.segmentation.state,
                               clearance_margin_m=margin, robot_radius=result.params.gvd.robot_radius)

    @classmethod
    def load(cls, out_dir: str | Path) -> TopoMap:
        """Load the output folder of ``swarmtopo build`` (or ``run``).

        Reads ``summary.json`` (the grid), ``maps.npz`` (``p_free``, ``obstacles``, ``agvd`` and,
        when present, ``state``) and ``topomap.json``; when the latter is missing the roadmap is
        rebuilt from the AGVD with the default pruning.

        Raises
        ------
        ParameterError
            `out_dir` lacks ``summary.json`` or ``maps.npz``, they are unreadable, or the files
            disagree with each other (see :func:`swarmtopo.outputs.load_maps`).
        """
        out = Path(out_dir)
        summary = load_summary(out)
        grid = Grid.from_dict(summary["grid"])
        maps = load_maps(out, summary=summary)
        p_free, obstacles, agvd, state = maps["p_free"], maps["obstacles"], maps["agvd"], maps.get("state")
        graph_file = out / FILE_NAMES[1]
        if graph_file.is_file():
            g = read_graph(graph_file)
            if list(g.graph.get("shape", [])) != list(grid.shape):
                raise ParameterError(f"{graph_file}: built on a grid of shape {g.graph.get('shape')}, but the maps "
                                     f"are {tuple(grid.shape)}")
            return cls(g, grid=grid, obstacles=obstacles, p_free=p_free, agvd=agvd, state=state)
        return cls.from_arrays(agvd, obstacles, grid, p_free=p_free, state=state)

    # ------------------------------------------------------------------ parts

    @property
    def unknown(self) -> np.ndarray:
        """(ny, nx) bool: the unknown cells (``state == 2``)."""
        cells: np.ndarray = self.state == 2
        return cells

    @property
    def blocked(self) -> np.ndarray:
        """(ny, nx) bool: the cells planning keeps out of (obstacles, walls and unknown cells)."""
        return blocked_cells(self.obstacles, self.state)

    @property
    def clearance(self) -> ClearanceField:
        """The exact clearance field of the blocked cells (cached)."""
        if self._field is None:
            self._field = ClearanceField(self.blocked, self.grid)
        return self._field

    @property
    def rays(self) -> Rays:
        """The representative points and upward rays of the obstacles, and of the interior unknown
        regions after them (:func:`~swarmtopo.gvd.blocked_sites`), cached."""
        if self._rays is None:
            unknown = self.unknown
            sites = blocked_sites(self.obstacles, unknown)[0] if unknown.any() else self.obstacles
            self._rays = obstacle_rays(sites, self.grid)
        return self._rays

    @property
    def n_obstacles(self) -> int:
        """Number of interior obstacles N_O."""
        return int(max(0, self.obstacles.max(initial=0)))

    @property
    def robot_radius(self) -> float:
        """The robot radius the roadmap was restricted to (graph attribute ``robot_radius``; 0 if none)."""
        return float(self.graph.graph.get("robot_radius", 0.0))

    @property
    def margin(self) -> float:
        """The positional-uncertainty margin the connectors keep, metres: the graph's
        ``clearance_margin_m`` (an evidence build's ``sigma_eff``; 0 if none)."""
        return float(self.graph.graph.get("clearance_margin_m", 0.0))

    @property
    def safe_cells(self) -> np.ndarray:
        """(ny, nx) bool: the cells plans move through away from their two ends: free cells whose
        centre clears the blocked cells by more than :attr:`margin` (and keeps the robot radius).
        The roadmap's cells are among them; a connector leaves them only on its lead-in from an
        end that lies within the margin."""
        cells: np.ndarray = self._safe_space().free.copy()
        return cells

    def _free_space(self) -> FreeSpace:
        """Grid moves for planning: through free cells whose centre has at least the robot radius."""
        if self._free is None:
            blocked = self.blocked
            if self.robot_radius > 0:
                blocked = blocked | (self.clearance.centres() < self.robot_radius)
            self._free = FreeSpace(blocked, self.grid)
        return self._free

    def _safe_space(self) -> FreeSpace:
        """Grid moves for the connectors: through the free cells whose centre clears the blocked
        cells by more than :attr:`margin` (the free space itself when there is no margin)."""
        if self._safe is None:
            free = self._free_space()
            if self.margin <= 0:
                self._safe = free
            else:
                c = self.clearance.centres()
                self._safe = FreeSpace(~free.free | (c <= self.margin), self.grid, cost=margin_cost(c, self.margin))
        return self._safe

    def _roadmap(self, min_clearance: float) -> Roadmap:
        key = float(min_clearance)
        if key not in self._roadmaps:
            self._roadmaps[key] = Roadmap(self.graph, self._safe_space(), min_clearance=key)
        return self._roadmaps[key]

    # ------------------------------------------------------------------ planning

    def plan(self, start: Any, goal: Any, *, k: int = 1, clearance_weight: float = 0.0,
             connect: Connect = "retract", min_clearance: float = 0.0,
             max_candidates: int | None = None) -> PlanResult:
        """Plan up to `k` collision-free paths in distinct homotopy classes.

        Parameters
        ----------
        start, goal : sequence of two floats
            ``(x, y)`` in metres, map coordinates.
        k : int, optional
            Number of homotopy classes wanted (default 1: the best path).
        clearance_weight : float, optional
            ``W`` in metres: edge cost ``length + W * ∫ ds / clearance`` (default 0: length).
        connect : {"retract", "shortest"}, optional
            How start and goal join the roadmap: clearance-ascent retraction (default) or the
            shortest grid path to the nearest roadmap cell (with a :attr:`margin`, the cheapest:
            see Notes).
        min_clearance : float, optional
            Roadmap edges whose minimum clearance is at most this (metres) are not used
            (default 0: only edges that touch an obstacle are dropped).
        max_candidates : int, optional
            Bound on the candidate paths examined for ``k > 1`` (default ``max(20, 10 k)``).

        Returns
        -------
        PlanResult
            ``paths`` cheapest first; ``complete`` False (with a ``message``) when fewer than `k`
            classes were found.

        Raises
        ------
        PlanningError
            Non-finite coordinates, a start or goal outside the map, in unknown space (the
            message says so), inside an obstacle or, on a roadmap restricted to a robot radius
            (:attr:`robot_radius`), closer than that to one, within the :attr:`margin` with no way
            out of it, or a goal unreachable from the start (through the cells clear of the margin).
        ParameterError
            Bad `k`, `clearance_weight`, `connect`, `min_clearance` or `max_candidates`.

        Notes
        -----
        See :mod:`swarmtopo.topomap._plan` for the algorithm. With a robot radius ``r > 0``
        the connectors from the start and the goal move only through cells whose centre has a
        clearance of at least ``r``, and the roadmap has only edges of clearance at least ``r``.
        With a positional-uncertainty :attr:`margin` ``m > 0`` (an evidence build's) the
        connectors keep their cell centres more than ``m`` from the blocked cells, as the
        roadmap does, after a lead-in out of the margin from an end that lies within it (a
        steepest clearance ascent; the end is refused when the ascent stalls first), and their
        grid paths minimise ``∫ (1 + m / (c - m)) ds`` rather than the length (``c`` the
        clearance): they keep to the middle of the free space where they can.
        """
        mc = float(min_clearance)
        if not (mc >= 0 and np.isfinite(mc)):
            raise ParameterError(f"min_clearance: expected a non-negative number of metres, got {min_clearance!r}")
        roadmap = self._roadmap(mc)
        unknown = self.unknown
        return plan_paths(self.clearance, self._free_space(), roadmap, self.rays, start, goal, k=k,
                          clearance_weight=clearance_weight, connect=connect, max_candidates=max_candidates,
                          unknown=unknown if unknown.any() else None, robot_radius=self.robot_radius,
                          safe=self._safe_space(), margin=self.margin)

    # ------------------------------------------------------------------ output

    def write(self, out_dir: str | Path) -> list[Path]:
        """Write ``topomap.graphml``, ``topomap.json`` and ``topomap.geojson`` (with the obstacles) into `out_dir`."""
        return write_graph_files(self.graph, out_dir, obstacles=obstacle_polygons(self.obstacles, self.grid))


def write_topomap(result: MapResult, out_dir: str | Path, *, clearance_margin_m: float | None = None) -> list[Path]:
    """Build the pruned roadmap of a pipeline result and write its three graph files.

    Called by :func:`swarmtopo.pipeline.write_outputs`; writes ``topomap.graphml``,
    ``topomap.json`` and ``topomap.geojson`` into `out_dir` and returns their paths. Unknown
    cells of the segmentation are blocked; `clearance_margin_m` (default the build's own,
    ``sigma_eff`` for a trust build) makes the reported clearances lower bounds.
    """
    return TopoMap.from_result(result, clearance_margin_m=clearance_margin_m).write(out_dir)
