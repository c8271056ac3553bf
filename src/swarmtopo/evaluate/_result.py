"""The result types of an evaluation: :class:`Passage` and :class:`Evaluation` (``evaluation.json``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["WALL_SITES", "Evaluation", "Passage"]

#: Site ids of the four domain edges.
WALL_SITES: dict[int, str] = {-1: "bottom wall", -2: "right wall", -3: "top wall", -4: "left wall"}


def _num(v: float | None) -> float | None:
    """`v` as a float for JSON: None for None, NaN and infinities."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _site_name(s: int) -> str:
    return WALL_SITES.get(int(s), f"obstacle {int(s)}")


@dataclass(frozen=True)
class Passage:
    """The narrowest stretch of the true GVD between two sites.

    Attributes
    ----------
    sites : tuple of int
        The two site ids (``1..N`` true obstacles, ``-1..-4`` walls; never two walls).
    width_m : float
        Free width of the passage in metres: the minimum over adjacent GVD cells ``c, n`` of the
        two sites of ``clearance(c) + clearance(n)`` (exact for grid-aligned walls).
    crossed : bool
        True when the AGVD runs through the whole throat: every true GVD cell of the pair on a
        boundary whose width is within two cells of `width_m` has an AGVD cell no farther than its
        clearance (that is, in the closed free disc around it; in a two-cell gap the AGVD holds one
        of the two cells, one clearance away from the other).
    """

    sites: tuple[int, int]
    width_m: float
    crossed: bool

    def to_dict(self) -> dict[str, Any]:
        return {"sites": [_site_name(s) for s in self.sites], "site_ids": list(self.sites),
                "width_m": _num(self.width_m), "crossed": bool(self.crossed)}


@dataclass(frozen=True)
class Evaluation:
    """The comparison of one map with the ground truth; see :mod:`swarmtopo.evaluate`.

    Attributes
    ----------
    domain : str
        Name of the domain.
    resolution : float
        Cell side of the common grid, metres.
    true_obstacles : int
        Number of true interior obstacles.
    n_obstacles : int
        The map's number of obstacles ``N_O``.
    count_correct : bool
        ``n_obstacles == true_obstacles``.
    iou : tuple of float
        Per true obstacle (in label order: row-major order of first cell), the IoU with its
        best-matching segmented obstacle (0 when none overlaps it).
    mean_iou : float
        Mean of `iou`; NaN without true obstacles.
    keepout_iou : tuple of float
        As `iou`, of the keep-out shapes (``maps.npz["obstacles"]``) when `iou` is of the
        best-estimate shapes (``maps.npz["estimate"]``); else the same as `iou`.
    mean_keepout_iou : float
        Mean of `keepout_iou`.
    agvd_cells : int
        Number of AGVD cells.
    agvd_error_mean_m, agvd_error_p95_m, agvd_error_max_m : float
        Mean, 95th percentile and maximum distance from the AGVD cells to the true GVD, metres
        (NaN without AGVD cells).
    agvd_reference : str
        The true GVD used: ``"swarmtopo.gvd.reference_gvd"``.
    agvd_cells_in_obstacles : int
        AGVD cells that are occupied in the true map.
    agvd_min_clearance_m : float
        Minimum clearance of the AGVD cells, metres (0 when one is in an obstacle; NaN when the
        AGVD is empty).
    agvd_betti : tuple of int
        ``(b0, b1)``: 8-connected components of the AGVD and holes (4-connected components of its
        complement that do not touch the grid boundary).
    agvd_loops : tuple of int
        Per hole, the number of true obstacles with a cell in it.
    agvd_topology_ok : bool
        ``b0`` equals the number of true free regions (8-connected components of the true free
        cells) holding AGVD cells -- 1 in a connected domain; a region the robots never reach may
        hold none -- and every hole contains exactly one true obstacle and every true obstacle
        lies in exactly one hole.
    planning_pairs, planning_planned, planning_safe_paths : int
        Start/goal pairs tried, pairs the roadmap planned, planned paths free of collisions.
    planning_success : float
        ``planning_planned / planning_pairs`` (NaN with no pair).
    planning_safe : float
        ``planning_safe_paths / planning_planned`` (NaN when nothing was planned).
    planning_method : str
        The planner used: ``"swarmtopo.topomap"``, the class name of another planner object, or
        ``"none"``.
    planner_cells_in_obstacles : int or None
        True occupied cells among the planner's ``safe_cells`` (:attr:`swarmtopo.topomap.TopoMap.safe_cells`:
        the cells its plans may cross away from their ends): where a plan could enter a true
        obstacle, whatever the start/goal pairs drawn. None for a planner without ``safe_cells``.
    planning_points, planning_points_in_obstacles : int
        Points of the planned paths (their waypoints and points every half cell along their
        segments, without the straight joins to the start and goal) and those in a true occupied
        cell or outside the grid (0 for a roadmap that keeps out of the true obstacles).
    nees : float or None
        Mean NEES of the log (2 degrees of freedom), None without true positions.
    free_as_obstacle_fraction : float
        Fraction of the true free cells that the map labels as obstacle (paper Fig. 8(c)).
    obstacle_as_free_fraction : float
        Fraction of the true interior-obstacle cells that the map labels as free.
    passages : tuple of Passage
        One per pair of sites with a common true GVD boundary (not wall-wall), narrowest first.
    narrowest_passage_m : float
        Width of the narrowest passage (NaN when there is none).
    narrowest_passage_crossed : bool or None
        Whether the AGVD runs through the narrowest passage (paper Fig. 8: the gap between the
        two central rectangles is missed); None when there is no passage.
    """

    domain: str
    resolution: float
    true_obstacles: int
    n_obstacles: int
    count_correct: bool
    iou: tuple[float, ...]
    mean_iou: float
    agvd_cells: int
    agvd_error_mean_m: float
    agvd_error_p95_m: float
    agvd_error_max_m: float
    agvd_reference: str
    agvd_cells_in_obstacles: int
    agvd_min_clearance_m: float
    agvd_betti: tuple[int, int]
    agvd_loops: tuple[int, ...]
    agvd_topology_ok: bool
    planning_pairs: int
    planning_planned: int
    planning_safe_paths: int
    planning_success: float
    planning_safe: float
    planning_method: str
    nees: float | None
    free_as_obstacle_fraction: float
    obstacle_as_free_fraction: float
    passages: tuple[Passage, ...] = field(default=())
    planning_points: int = 0
    planning_points_in_obstacles: int = 0
    planner_cells_in_obstacles: int | None = None
    narrowest_passage_m: float = math.nan
    narrowest_passage_crossed: bool | None = None
    keepout_iou: tuple[float, ...] = ()
    mean_keepout_iou: float = math.nan

    @property
    def map_correct(self) -> bool:
        """The number of obstacles is right and the AGVD's loops match the true obstacles."""
        return bool(self.count_correct and self.agvd_topology_ok)

    def to_dict(self) -> dict[str, Any]:
        """The ``evaluation.json`` form (NaN becomes null)."""
        return {
            "domain": self.domain,
            "resolution": self.resolution,
            "true_obstacles": self.true_obstacles,
            "n_obstacles": self.n_obstacles,
            "count_correct": self.count_correct,
            "iou": [_num(v) for v in self.iou],
            "mean_iou": _num(self.mean_iou),
            "keepout_iou": [_num(v) for v in self.keepout_iou],
            "mean_keepout_iou": _num(self.mean_keepout_iou),
            "agvd_cells": self.agvd_cells,
            "agvd_error_mean_m": _num(self.agvd_error_mean_m),
            "agvd_error_p95_m": _num(self.agvd_error_p95_m),
            "agvd_error_max_m": _num(self.agvd_error_max_m),
            "agvd_reference": self.agvd_reference,
            "agvd_cells_in_obstacles": self.agvd_cells_in_obstacles,
            "agvd_min_clearance_m": _num(self.agvd_min_clearance_m),
            "agvd_betti": list(self.agvd_betti),
            "agvd_loops": list(self.agvd_loops),
            "agvd_topology_ok": self.agvd_topology_ok,
            "map_correct": self.map_correct,
            "planning_pairs": self.planning_pairs,
            "planning_planned": self.planning_planned,
            "planning_safe_paths": self.planning_safe_paths,
            "planning_success": _num(self.planning_success),
            "planning_safe": _num(self.planning_safe),
            "planning_method": self.planning_method,
            "planning_points": self.planning_points,
            "planning_points_in_obstacles": self.planning_points_in_obstacles,
            "planner_cells_in_obstacles": self.planner_cells_in_obstacles,
            "nees": None if self.nees is None else _num(self.nees),
            "free_as_obstacle_fraction": _num(self.free_as_obstacle_fraction),
            "obstacle_as_free_fraction": _num(self.obstacle_as_free_fraction),
            "narrowest_passage_m": _num(self.narrowest_passage_m),
            "narrowest_passage_crossed": self.narrowest_passage_crossed,
            "passages": [p.to_dict() for p in self.passages],
        }
