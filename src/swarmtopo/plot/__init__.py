"""Figures. Every plotting function takes ``ax=None``, draws, and returns the Axes; none calls ``show()``.

matplotlib is imported inside the functions (with the non-interactive Agg backend when no
backend has been chosen), so importing swarmtopo never pulls in a GUI toolkit.

- maps (``_maps``): :func:`plot_domain`, :func:`plot_log`, :func:`plot_probability` (Fig. 5),
  :func:`plot_filtration` (Fig. 2), :func:`plot_segmentation` (Fig. 7),
  :func:`plot_wave_stage` (Fig. 3), :func:`plot_agvd` (Fig. 4);
- :func:`plot_barcode` (Fig. 6, ``_barcode``); :func:`plot_topomap` (the roadmap and planned
  paths, ``_topomap``);
- the map's trust (``_trust``): :func:`plot_coverage` (the coverage map) and :func:`plot_state`
  (the three-state map: free, obstacle, unknown);
- figure files (``_figures``): :func:`write_build_figures` (one build's ``figures/``),
  :func:`truth_figure` (the AGVD beside the true GVD) and :func:`true_occupancy`,
  :func:`plot_success_rate` and :func:`write_success_figure` (an experiment's sweep of robots);
- plumbing (``_base``): :func:`pyplot`, :func:`new_axes`, :func:`figure_format`,
  :func:`save_figure`.
"""

from ._barcode import plot_barcode
from ._base import OBSTACLE_COLOUR, figure_format, new_axes, pyplot, save_figure
from ._figures import plot_success_rate, true_occupancy, truth_figure, write_build_figures, write_success_figure
from ._maps import plot_agvd, plot_domain, plot_filtration, plot_log, plot_probability, plot_segmentation, plot_wave_stage
from ._topomap import plot_topomap
from ._trust import STATE_COLOURS, plot_coverage, plot_state

__all__ = [
    "OBSTACLE_COLOUR",
    "STATE_COLOURS",
    "figure_format",
    "new_axes",
    "plot_agvd",
    "plot_barcode",
    "plot_coverage",
    "plot_domain",
    "plot_filtration",
    "plot_log",
    "plot_probability",
    "plot_segmentation",
    "plot_state",
    "plot_success_rate",
    "plot_topomap",
    "plot_wave_stage",
    "pyplot",
    "save_figure",
    "true_occupancy",
    "truth_figure",
    "write_build_figures",
    "write_success_figure",
]
