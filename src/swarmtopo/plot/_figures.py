"""Figure files: the paper's figures of one build, and the success rate of an experiment."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._digital import interior_components
from ..domain import rasterize
from ..grid import Grid
from ..gvd import reference_gvd
from ._barcode import plot_barcode
from ._base import MAX_DISPLAY_PIXELS, display_raster, new_axes, pyplot, save_figure
from ._maps import plot_agvd, plot_probability, plot_segmentation
from ._trust import plot_coverage, plot_state

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..pipeline import MapResult

__all__ = ["plot_success_rate", "true_occupancy", "write_build_figures", "write_success_figure"]


def write_build_figures(result: MapResult, fig_dir: str | Path) -> list[Path]:
    """Write the paper's Figs. 4-7 of one build into `fig_dir` (created).

    Parameters
    ----------
    result : MapResult
        A build of :func:`swarmtopo.pipeline.build_map` or ``build_from_occupancy``.
    fig_dir : str or Path

    Returns
    -------
    list of Path
        ``p_free.png``, ``barcode.png`` (not for an occupancy build), ``segmentation.png`` (with
        the true outlines when the truth is known), ``agvd.png``, when the build knows its domain
        ``agvd_truth.png`` (the built AGVD and the true GVD side by side, both over the true
        obstacles), and, for a build from a log, ``coverage.png`` and ``state.png`` (the
        three-state map with each obstacle's confidence).

    Every raster is drawn as an image, reduced to at most
    :data:`~swarmtopo.plot._base.MAX_DISPLAY_PIXELS` a side, so big maps stay cheap.
    """
    plt = pyplot()
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    written = []
    truth = true_occupancy(result)
    fig, ax = plt.subplots(figsize=(6, 6), constrained_layout=True)
    plot_probability(result.p_free, result.grid, ax)
    written.append(save_figure(fig, fig_dir / "p_free.png"))
    if result.barcode is not None:
        fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
        bc = result.barcode
        plot_barcode(bc.to_list(), ax, delta_min=bc.delta_min, delta_max=bc.delta_max, delta_opt=bc.delta_opt)
        written.append(save_figure(fig, fig_dir / "barcode.png"))
    fig, ax = plt.subplots(figsize=(7.6, 6), constrained_layout=True)
    plot_segmentation(result.segmentation.labels, result.grid, ax, boundary=result.segmentation.boundary,
                      truth=truth if result.source == "log" else None, estimate=result.segmentation.estimate)
    written.append(save_figure(fig, fig_dir / "segmentation.png"))
    fig, ax = plt.subplots(figsize=(6, 6), constrained_layout=True)
    plot_agvd(result.agvd.mask, result.grid, ax, obstacles=result.segmentation.labels,
              title="AGVD over the segmented obstacles")
    written.append(save_figure(fig, fig_dir / "agvd.png"))
    if truth is not None:
        written.append(save_figure(truth_figure(result.agvd.mask, truth, result.grid), fig_dir / "agvd_truth.png"))
    if result.source == "log":
        written += _trust_figures(result, fig_dir)
    return written


def true_occupancy(result: MapResult) -> np.ndarray | None:
    """The true occupancy (ny, nx) bool on the build's grid: the input map of an occupancy build,
    the rasterised domain of a log build (None when the domain is unknown)."""
    if result.source == "occupancy":
        return np.asarray(result.p_free <= 0.0)
    if result.domain is None:
        return None
    occ = rasterize(result.domain, result.grid.resolution).occupied
    return occ if occ.shape == result.grid.shape else None


def truth_figure(agvd: np.ndarray, truth: np.ndarray, grid: Grid) -> Any:
    """Two panels over the true obstacles: the built AGVD, and the true GVD (exact distance transform).

    On a big map the true GVD is that of the truth reduced to the figure's pixels (each block
    occupied when any of its cells is), which is what the panel can show anyway; the title
    says so.
    """
    shown = display_raster(truth, "any")
    k = -(-max(truth.shape) // MAX_DISPLAY_PIXELS)
    coarse = grid if k <= 1 else Grid(grid.resolution * k, grid.origin, shown.shape)
    true_gvd = reference_gvd(interior_components(shown)[0], coarse)
    aspect = truth.shape[0] / max(truth.shape[1], 1)
    fig, (left, right) = pyplot().subplots(1, 2, figsize=(11, min(9.0, max(3.0, 5.0 * aspect + 1.0))),
                                           constrained_layout=True)
    plot_agvd(agvd, grid, left, truth=truth, title="built roadmap (AGVD)")
    note = "" if k <= 1 else f", at {k}x{k}-cell blocks"
    plot_agvd(true_gvd, coarse, right, truth=shown, colour="#d62728",
              title=f"true GVD of the true obstacles{note}")
    right.set_xlim(grid.extent[0], grid.extent[1])
    right.set_ylim(grid.extent[2], grid.extent[3])
    fig.suptitle("the roadmap against the ground truth (true obstacles in blue)")
    return fig


def _trust_figures(result: MapResult, fig_dir: Path) -> list[Path]:
    """``coverage.png`` and ``state.png`` of a build from a log (when it has those maps)."""
    plt = pyplot()
    written = []
    level = result.params.confidence.level if result.params.score == "evidence" else None
    if result.coverage is not None:
        fig, ax = plt.subplots(figsize=(6.6, 6), constrained_layout=True)
        plot_coverage(result.coverage, result.grid, ax, level=level)
        written.append(save_figure(fig, fig_dir / "coverage.png"))
    if result.state is not None:
        fig, ax = plt.subplots(figsize=(6, 6), constrained_layout=True)
        obstacles = [] if result.assessment is None else [o.to_dict() for o in result.assessment.obstacles]
        plot_state(result.state, result.grid, ax, obstacles=obstacles)
        written.append(save_figure(fig, fig_dir / "state.png"))
    return written


def plot_success_rate(groups: Sequence[Mapping[str, Any]], domain: str, ax: Axes | None = None, *,
                      n_seeds: int, show_speed: bool = False) -> Axes:
    """The rate of runs that find the right number of obstacles against the number of robots.

    Parameters
    ----------
    groups : sequence of mapping
        Experiment groups (:func:`swarmtopo.experiment.aggregate`): ``domain``, ``robots``,
        ``duration_s``, ``speed_m_s`` and ``count_correct_rate``; only those of `domain` are drawn,
        one line per (duration, speed).
    domain : str
        The domain label.
    ax : matplotlib Axes, optional
    n_seeds : int
        Seeds per point, for the title.
    show_speed : bool
        Name the speed in the legend (when the experiment sweeps it).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = new_axes(ax, figsize=(5.2, 4))
    series: dict[tuple[Any, Any], list[Mapping[str, Any]]] = {}
    for g in groups:
        if g["domain"] == domain:
            series.setdefault((g["duration_s"], g["speed_m_s"]), []).append(g)
    for (t, v), gs in sorted(series.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0)):
        gs = sorted(gs, key=lambda g: g["robots"])
        label = f"T = {t:g} s" + (f", v = {v:g} m/s" if show_speed else "")
        ax.plot([g["robots"] for g in gs], [g["count_correct_rate"] for g in gs], "o-", label=label)
    counts = sorted({g["robots"] for g in groups if g["domain"] == domain})
    if counts[-1] >= 4 * counts[0]:
        ax.set_xscale("log")
    ax.set_xticks(counts, [str(c) for c in counts])
    ax.minorticks_off()
    ax.set_xlabel("number of robots N")
    ax.set_ylabel("success rate of $N_O$")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{domain}: correct number of obstacles ({n_seeds} seeds)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def write_success_figure(groups: Sequence[Mapping[str, Any]], path: str | Path, *, n_seeds: int,
                         show_speed: bool = False) -> Path:
    """Write :func:`plot_success_rate` for every domain of `groups`, side by side, to `path`."""
    domains = list(dict.fromkeys(g["domain"] for g in groups))
    fig, axes = pyplot().subplots(1, len(domains), figsize=(5.2 * len(domains), 4), constrained_layout=True,
                                  squeeze=False)
    for ax, dom in zip(axes[0], domains):
        plot_success_rate(groups, dom, ax, n_seeds=n_seeds, show_speed=show_speed)
    return save_figure(fig, path)
