"""The score tiles of :class:`~swarmtopo.pipeline.IncrementalMap`: one array, a slot per robot group,
so that a batch of records is added to all its tiles in one kernel call."""

from __future__ import annotations

import numpy as np

from ..probability._records import PreparedRecords, accumulate_score, accumulate_tiles

__all__ = ["Group", "TileStack"]

#: A robot group: its robot ids in increasing order (the order its tile adds their records).
Group = tuple[int, ...]


class TileStack:
    """Tiles of shape `shape` in one C-contiguous (capacity, ny, nx) float64 array.

    Examples
    --------
    >>> st = TileStack((2, 3))
    >>> st.add((4,)), st.add((7,)), (4,) in st
    (0, 1, True)
    >>> st.keep_only({(7,)}); st.add((9,))
    0
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = shape
        self.array = np.zeros((0, *shape), dtype=np.float64)
        self.slot: dict[Group, int] = {}
        self._free: list[int] = []

    def __contains__(self, group: object) -> bool:
        return group in self.slot

    def add(self, group: Group) -> int:
        """A zeroed slot for `group` (the array grows by doubling); returns its index."""
        if not self._free:
            cap = self.array.shape[0]
            grown = np.zeros((max(4, 2 * cap), *self.shape), dtype=np.float64)
            grown[:cap] = self.array
            self.array = grown
            self._free = list(range(grown.shape[0] - 1, cap - 1, -1))
        j = self._free.pop()
        self.array[j] = 0.0
        self.slot[group] = j
        return j

    def keep_only(self, groups: set[Group]) -> None:
        """Free the slots of the groups not in `groups`."""
        for g in [g for g in self.slot if g not in groups]:
            self._free.append(self.slot.pop(g))

    def accumulate(self, rec: PreparedRecords, slots: np.ndarray) -> None:
        """Add record ``k`` of `rec` to the tile of slot ``slots[k]`` (record order within a tile)."""
        accumulate_tiles(rec, np.ascontiguousarray(slots, dtype=np.int64), self.array)

    def rebuild(self, group: Group, rec: PreparedRecords) -> None:
        """Set `group`'s tile to the score of `rec`'s records, in their order."""
        j = self.slot[group] if group in self.slot else self.add(group)
        self.array[j] = 0.0
        accumulate_score(rec, np.arange(rec.mx.shape[0]), self.array[j])

    def stacked(self, groups: list[Group]) -> np.ndarray:
        """(len(groups), ny, nx) copy of the tiles of `groups`, in that order."""
        out: np.ndarray = self.array[[self.slot[g] for g in groups]] if groups else np.zeros((0, *self.shape))
        return out
