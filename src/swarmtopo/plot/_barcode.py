"""The barcode diagram (the paper's Fig. 6)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ._base import new_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["plot_barcode"]


def plot_barcode(bars: Sequence[Mapping[str, Any]], ax: Axes | None = None, *, delta_min: float = 0.1,
                 delta_max: float = 0.9, delta_opt: float | None = None, title: str | None = None) -> Axes:
    """Barcode diagram (the paper's Fig. 6): H0 and H1 bars in delta units, arrows for survivors.

    Parameters
    ----------
    bars : sequence of mapping
        The ``summary.json`` form: ``{"dim": 0 or 1, "birth": delta, "death": delta or None}``
        (None for an arrow, a bar that never dies).
    ax : matplotlib Axes, optional
    delta_min, delta_max : float
        The filtration range drawn.
    delta_opt : float, optional
        Marked with a dashed line.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.collections import LineCollection  # lazy: heavy, optional for the library

    ax = new_axes(ax, figsize=(7, 5))
    order = sorted(bars, key=lambda b: (b["dim"], b["birth"], -(b["death"] or 99)))
    y = 0
    ticks, labels = [], []
    for dim in (0, 1):
        group = [b for b in order if b["dim"] == dim]
        if not group:
            continue
        start = y
        colour = "C0" if dim == 0 else "C3"
        rows = np.arange(start, start + len(group))
        ends = [delta_max if b["death"] is None else b["death"] for b in group]
        segments = [[(float(b["birth"]), float(r)), (float(e), float(r))] for b, r, e in zip(group, rows, ends)]
        ax.add_collection(LineCollection(segments, colors=colour, linewidths=2 if len(group) < 200 else 1))
        for b, r in zip(group, rows):
            if b["death"] is None:
                ax.annotate("", xy=(delta_max + 0.03, r), xytext=(delta_max - 0.01, r),
                            arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5})
        y += len(group)
        ticks.append((start + y - 1) / 2)
        labels.append(f"$H_{dim}$ ({len(group)})")
        y += 2
    if delta_opt is not None:
        ax.axvline(delta_opt, color="k", ls="--", lw=1)
        ax.text(delta_opt, y, rf" $\delta_{{opt}}$ = {delta_opt:.3f}", va="bottom", ha="left", fontsize=9)
    ax.set_xlim(delta_min - 0.02, delta_max + 0.06)
    ax.set_ylim(-1, y + 2)
    ax.set_yticks(ticks, labels)
    ax.set_xlabel(r"filtration parameter $\delta$")
    ax.set_title(title if title is not None else "barcode")
    return ax
