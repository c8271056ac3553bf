"""The figures of the report: each stage drawn by :mod:`swarmtopo.plot`, as embedded PNG images."""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import ndimage

from .. import plot
from ..domain import Domain, rasterize
from ..errors import SwarmtopoError
from ..grid import Grid
from ..logs import RobotLog
from ..outputs import STATE_UNKNOWN
from ..topomap import PlanResult, TopoMap

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["ReportFigure", "example_plan", "report_figures"]

_DPI = 100


@dataclass(frozen=True)
class ReportFigure:
    """One embedded figure of the report.

    Attributes
    ----------
    key : str
        Identifier, also the HTML anchor (``"p_free"``, ``"filtration"``, ...).
    title : str
        Section heading.
    caption : str
        What the figure shows (plain text).
    png : bytes
        The PNG image.
    """

    key: str
    title: str
    caption: str
    png: bytes

    def data_uri(self) -> str:
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


# --------------------------------------------------------------------------- figures


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    plot.pyplot().close(fig)
    return buf.getvalue()


def _subplots(n: int = 1, *, figsize: tuple[float, float] = (6, 6)) -> tuple[Figure, Any]:
    """A new figure with `n` axes side by side (one Axes, or an array of them)."""
    fig, axes = plot.pyplot().subplots(1, n, figsize=figsize, constrained_layout=True)
    return fig, axes


def _bars_alive(bars: Sequence[Mapping[str, Any]], delta: float) -> tuple[int, int]:
    alive = [0, 0]
    for b in bars:
        death = math.inf if b.get("death") is None else float(b["death"])
        if float(b["birth"]) <= delta < death and int(b["dim"]) in (0, 1):
            alive[int(b["dim"])] += 1
    return alive[0], alive[1]


def _filtration_deltas(delta_min: float, delta_max: float, delta_opt: float | None) -> list[float]:
    if delta_opt is None or not (delta_min < delta_opt < delta_max):
        return [float(v) for v in np.linspace(delta_min, delta_max, 4)]
    lo = delta_min + 0.5 * (delta_opt - delta_min)
    return [delta_min, lo, delta_opt, delta_max]


def _wave_levels(distance: np.ndarray) -> list[float]:
    finite = distance[np.isfinite(distance) & (distance > 0)]
    if finite.size == 0:
        return []
    top = float(finite.max())
    return [top * f for f in (0.15, 0.35, 0.6, 1.0)]


def _trajectories_figure(log: RobotLog, domain: Domain | None) -> ReportFigure:
    fig, ax = _subplots(figsize=(7.6, 6))
    plot.plot_log(log, domain, ax, n_robots=4)
    return ReportFigure("trajectories", "Robot trajectories",
                        f"Estimated (solid) and true (dashed) paths of 4 robots spread over the {log.n_robots}, "
                        f"with 2-sigma covariance ellipses showing the growing odometry uncertainty.", _png(fig))


def _probability_figure(p_free: np.ndarray, grid: Grid) -> ReportFigure:
    fig, ax = _subplots()
    plot.plot_probability(p_free, grid, ax)
    return ReportFigure("p_free", "Probability that each cell is free (Fig. 5)",
                        "p_free over the grid in bands of 0.09; low values (dark) are taken for obstacles.",
                        _png(fig))


def _homology_figures(summary: Mapping[str, Any], p_free: np.ndarray, grid: Grid) -> list[ReportFigure]:
    """Filtration snapshots (Fig. 2) and the barcode (Fig. 6); none for an occupancy build."""
    if summary.get("source", "log") == "occupancy":
        return []
    params = summary.get("parameters") or {}
    bars = list(summary.get("barcode") or [])
    delta_opt = summary.get("delta_opt")
    delta_min = float(params.get("delta_min", 0.1))
    delta_max = float(params.get("delta_max", 0.9))
    deltas = _filtration_deltas(delta_min, delta_max, delta_opt)
    fig, axes = _subplots(len(deltas), figsize=(3.2 * len(deltas), 3.6))
    for ax, d in zip(np.atleast_1d(axes), deltas):
        b0, b1 = _bars_alive(bars, d)
        tag = " = δopt" if delta_opt is not None and d == delta_opt else ""
        plot.plot_filtration(p_free, grid, d, ax, title=f"δ = {d:.3f}{tag}\nβ0 = {b0}, β1 = {b1}")
    filtration = ReportFigure("filtration", "Filtration snapshots (Fig. 2)",
                              "The complex K_δ (red: cells with p_free ≥ 1 − δ) at a few values of δ, with the "
                              "Betti numbers read off the barcode.", _png(fig))
    fig, ax = _subplots(figsize=(7, 4.5))
    plot.plot_barcode(bars, ax, delta_min=delta_min, delta_max=delta_max, delta_opt=delta_opt)
    n_h1 = sum(1 for b in bars if b.get("dim") == 1 and b.get("death") is None)
    barcode = ReportFigure("barcode", "Barcode (Fig. 6)",
                           f"H0 and H1 bars of the filtration; arrows are the persistent features "
                           f"({n_h1} H1 arrow(s) = obstacles). The dashed line marks δopt.", _png(fig))
    return [filtration, barcode]


def _segmentation_figure(obstacles: np.ndarray, grid: Grid, boundary: np.ndarray | None,
                         domain: Domain | None, estimate: np.ndarray | None = None) -> ReportFigure:
    fig, ax = _subplots(figsize=(7.6, 6))
    plot.plot_segmentation(obstacles, grid, ax, boundary=None if boundary is None else np.asarray(boundary),
                           truth=domain, estimate=None if estimate is None else np.asarray(estimate))
    truth = " The true obstacles are outlined in red." if domain is not None else ""
    margin = (" The pale cells are the keep-out margin: the roadmap keeps out of them, but they lie outside "
              "the best estimate of the obstacle's shape." if estimate is not None else "")
    return ReportFigure("segmentation", "Segmented obstacles (Fig. 7)",
                        "One colour per segmented obstacle, boundaries in black, wall-attached "
                        "low-probability cells in grey." + margin + truth, _png(fig))


def _wave_figure(maps: Mapping[str, np.ndarray], grid: Grid, obstacles: np.ndarray,
                 agvd: np.ndarray) -> ReportFigure | None:
    """Stages of the wave propagation (Fig. 3); None without the distance and sites arrays."""
    distance, sites = maps.get("distance"), maps.get("sites")
    if distance is None or sites is None:
        return None
    distance = np.asarray(distance, dtype=np.float64)
    sites = np.asarray(sites)
    levels = _wave_levels(distance)
    if not levels:
        return None
    fig, axes = _subplots(len(levels), figsize=(3.2 * len(levels), 3.6))
    for ax, lev in zip(np.atleast_1d(axes), levels):
        plot.plot_wave_stage(distance, sites, grid, lev, ax, obstacles=obstacles, agvd=agvd)
    return ReportFigure("wave", "Wave propagation (Fig. 3)",
                        "The wave from the obstacle boundaries and the walls at increasing distance: "
                        "cells reached so far coloured by their nearest site, AGVD cells found so far in "
                        "black, segmented obstacles in blue.", _png(fig))


def _true_occupancy(domain: Domain, grid: Grid) -> np.ndarray | None:
    """The true occupancy of `domain` on the map's grid (None when the grids differ)."""
    occ = rasterize(domain, grid.resolution)
    return occ.occupied if occ.grid.shape == grid.shape else None


def _agvd_figure(agvd: np.ndarray, grid: Grid, obstacles: np.ndarray, domain: Domain | None) -> ReportFigure:
    truth = None if domain is None else _true_occupancy(domain, grid)
    if truth is not None:
        fig = plot.truth_figure(agvd, truth, grid)
        fig.set_dpi(_DPI)
        return ReportFigure("agvd", "Topological map against the true GVD (Fig. 4)",
                            "The built roadmap (AGVD, black, left) and the true GVD of the true obstacles "
                            "(exact distance transform, red, right), both over the true obstacles (blue).", _png(fig))
    fig, ax = _subplots()
    if domain is not None:
        plot.plot_agvd(agvd, grid, ax, domain=domain, title="AGVD over the true map")
        caption = "The topological map (AGVD, black) over the true obstacles (blue)."
    else:
        plot.plot_agvd(agvd, grid, ax, obstacles=obstacles, title="AGVD over the segmented obstacles")
        caption = "The topological map (AGVD, black) over the segmented obstacles (the true map is not known)."
    return ReportFigure("agvd", "Topological map (Fig. 4)", caption, _png(fig))


def _corner_cell(free: np.ndarray, grid: Grid, corner: tuple[float, float]) -> tuple[float, float] | None:
    """The centre of the free cell nearest `corner` (metres), or None without free cells."""
    iy, ix = np.nonzero(free)
    if iy.size == 0:
        return None
    xs, ys = grid.x_centers[ix], grid.y_centers[iy]
    i = int(np.argmin((xs - corner[0]) ** 2 + (ys - corner[1]) ** 2))
    return float(xs[i]), float(ys[i])


def example_plan(topomap: TopoMap, maps: Mapping[str, np.ndarray], grid: Grid, *, k: int = 2) -> PlanResult | None:
    """Up to `k` paths between free cells near opposite corners of the map (a tenth of the map in
    from them, and 3 cells clear of obstacles, walls and unknown space), lower-left to
    upper-right, else lower-right to upper-left; None when neither pair can be planned."""
    free = ndimage.binary_erosion(~topomap.blocked, iterations=3, border_value=0)
    if not free.any():
        free = ~topomap.blocked
    x0, x1, y0, y1 = grid.extent
    dx, dy = 0.1 * (x1 - x0), 0.1 * (y1 - y0)
    x0, x1, y0, y1 = x0 + dx, x1 - dx, y0 + dy, y1 - dy
    for a, b in (((x0, y0), (x1, y1)), ((x1, y0), (x0, y1))):
        start, goal = _corner_cell(free, grid, a), _corner_cell(free, grid, b)
        if start is None or goal is None or start == goal:
            continue
        try:
            return topomap.plan(start, goal, k=k)
        except SwarmtopoError:  # not joined (another free region, unknown space): try the other corners
            continue
    return None


def _roadmap_figure(maps: Mapping[str, np.ndarray], grid: Grid, obstacles: np.ndarray,
                    agvd: np.ndarray) -> ReportFigure:
    """The roadmap graph with its nodes and an example plan (start and goal marked)."""
    state = maps.get("state")
    tm = TopoMap.from_arrays(agvd, obstacles, grid, p_free=np.asarray(maps["p_free"], dtype=np.float64),
                             state=None if state is None else np.asarray(state))
    plan = example_plan(tm, maps, grid)
    fig, ax = _subplots(figsize=(6.4, 7))
    plot.plot_topomap(tm, paths=() if plan is None else plan.paths, ax=ax)
    g = tm.graph
    text = (f"The roadmap as a graph: {g.number_of_nodes()} nodes (junctions and ends, grey dots) and "
            f"{g.number_of_edges()} edges along the AGVD, over the segmented obstacles (blue).")
    if plan is not None:
        p = plan.paths[0]
        text += (f" Example plan from ({p.polyline[0, 0]:.2f}, {p.polyline[0, 1]:.2f}) m (start) to "
                 f"({p.polyline[-1, 0]:.2f}, {p.polyline[-1, 1]:.2f}) m (goal): {len(plan.paths)} path(s) in "
                 f"distinct homotopy classes, the shortest {p.length:.2f} m with clearance {p.min_clearance:.3f} m "
                 "(swarmtopo plan OUT --start X Y --goal X Y --k 2).")
    else:
        text += " No example plan: no two opposite corners of the map are joined by free space."
    return ReportFigure("roadmap", "Roadmap graph and an example plan", text, _png(fig))


def _coverage_figure(coverage: np.ndarray, grid: Grid, summary: Mapping[str, Any]) -> ReportFigure:
    params = summary.get("parameters") or {}
    level = params.get("confidence_level") if params.get("score") == "evidence" else None
    fig, ax = _subplots(figsize=(6.6, 6))
    plot.plot_coverage(coverage, grid, ax, level=None if level is None else float(level))
    line = "" if level is None else f" The black line is coverage = {float(level):g}: below it a cell is unknown."
    return ReportFigure("coverage", "Coverage",
                        "The probability that a free cell here would have been covered by at least one "
                        "well-localised record: 0 where the data says nothing, 1 where it constrains the cell."
                        + line, _png(fig))


def _state_figure(state: np.ndarray, grid: Grid, summary: Mapping[str, Any]) -> ReportFigure:
    fig, ax = _subplots()
    obstacles = [o for o in summary.get("obstacles") or [] if "label" in o and "centroid" in o]
    plot.plot_state(state, grid, ax, obstacles=obstacles)
    n_unknown = int(np.count_nonzero(state == STATE_UNKNOWN))
    model = summary.get("confidence_model") or {}
    parts = [f"{v:.3g} m^2 {what}" for v, what in (
        (model.get("candidate_holes_m2"), "are holes not counted that may still be obstacles"),
        (model.get("hidden_obstacle_m2"), "are free space where an obstacle too blurred to count could hide"))
        if isinstance(v, (int, float)) and v > 0]
    held = ", of which " + " and ".join(parts) if parts else ""
    return ReportFigure("state", "Free, obstacle and unknown space",
                        f"The three-state map: free (white), obstacle (blue), unknown (orange, {n_unknown} cells"
                        f"{held}: the roadmap never enters them). Each obstacle is marked with its label and "
                        "confidence.", _png(fig))


def report_figures(summary: Mapping[str, Any], maps: Mapping[str, np.ndarray], *,
                   domain: Domain | None = None, log: RobotLog | None = None) -> list[ReportFigure]:
    """Render the report's figures.

    Parameters
    ----------
    summary : mapping
        The ``summary.json`` contract (grid, barcode, delta_opt, parameters, ...).
    maps : mapping of str to ndarray
        The ``maps.npz`` arrays: ``p_free`` (ny, nx) float64, ``obstacles`` (ny, nx) int32,
        ``agvd`` (ny, nx) bool and, when present, ``boundary`` (ny, nx) int32, ``distance``
        (ny, nx) float64 metres, ``sites`` (ny, nx) int32, ``coverage`` (ny, nx) float64 and
        ``state`` (ny, nx) int8.
    domain : Domain, optional
        The true domain (for the AGVD over the true map and the trajectories).
    log : RobotLog, optional
        The robot log (trajectories).

    Returns
    -------
    list of ReportFigure
        In page order; stages whose data is missing are left out.
    """
    grid = Grid.from_dict(summary["grid"])
    p_free = np.asarray(maps["p_free"], dtype=np.float64)
    obstacles = np.asarray(maps["obstacles"])
    agvd = np.asarray(maps["agvd"], dtype=bool)
    figs: list[ReportFigure] = []
    if log is not None:
        figs.append(_trajectories_figure(log, domain))
    figs.append(_probability_figure(p_free, grid))
    if "coverage" in maps and summary.get("source", "log") == "log":
        figs.append(_coverage_figure(np.asarray(maps["coverage"], dtype=np.float64), grid, summary))
    figs += _homology_figures(summary, p_free, grid)
    figs.append(_segmentation_figure(obstacles, grid, maps.get("boundary"), domain, maps.get("estimate")))
    if "state" in maps:
        figs.append(_state_figure(np.asarray(maps["state"]), grid, summary))
    wave = _wave_figure(maps, grid, obstacles, agvd)
    if wave is not None:
        figs.append(wave)
    figs.append(_agvd_figure(agvd, grid, obstacles, domain))
    figs.append(_roadmap_figure(maps, grid, obstacles, agvd))
    return figs
