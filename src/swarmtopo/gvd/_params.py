"""The parameters of the AGVD stage, their defaults and allowed values in one place."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .._validate import check_choice, check_number

__all__ = ["SPECK_CELLS", "GvdParams", "default_min_obstacle_area"]

#: The default speck size, in cells: a 2 x 2 block.
SPECK_CELLS = 4


def default_min_obstacle_area(resolution: float) -> float:
    """The default ``min_obstacle_area`` (m^2) at a cell side of `resolution` metres: ``4 h^2``.

    A single range return, or a quantisation error, marks at most the 2 x 2 block of cells
    around a cell corner; so an occupied (or free) component of at most four cells is the map's
    own noise, not an obstacle nor a place. Anything larger is kept: removing a real obstacle
    (a post of one or two cells) would let the roadmap through it.

    Examples
    --------
    >>> default_min_obstacle_area(0.05)
    0.01
    """
    return round(SPECK_CELLS * float(resolution) ** 2, 15)


@dataclass(frozen=True)
class GvdParams:
    """Options of the AGVD stage (paper Sec. IV-A3, Algorithm 1) and of the roadmap it gives.

    Attributes
    ----------
    method : {"euclidean", "literal"}
        ``"euclidean"`` (default): the corrected wave propagation of Algorithm 1 with exact
        squared Euclidean priorities, repair and a topology check. ``"literal"``: lines 17-34 of
        Algorithm 1 as printed (4-neighbours, unit distances), kept for comparison.
    roadmap : {"corridors", "gvd"}
        ``"corridors"`` (default of the builds): the GVD between distinct obstacles plus the
        medial axis of every corridor that one obstacle lines on both sides, as a deformation
        retract of the free space (:mod:`swarmtopo.gvd._corridors`). ``"gvd"``: the paper's pure
        GVD (the four walls as sites, bit for bit the AGVD of version 0.x). Only with
        ``method="euclidean"``; ``--score paper`` builds always use ``"gvd"``.
    robot_radius : float
        Metres (default 0: a point robot). Roadmap edges whose minimum clearance is below it are
        dropped from the roadmap graph, so planning and the exports respect it.
    min_obstacle_area : float or None
        Occupancy builds only: occupied components (specks) and free components (tiny free
        islands, never the largest) whose area is at most this many m^2 are removed (set free,
        resp. occupied) before the map is built. None (default):
        :func:`default_min_obstacle_area` of the map's resolution (2 x 2 cells); 0 keeps every
        component.

    Raises
    ------
    ParameterError
        When `method` or `roadmap` is not an allowed value, or a size is negative.

    Examples
    --------
    >>> GvdParams().method, GvdParams().roadmap
    ('euclidean', 'corridors')
    >>> GvdParams.METHODS, GvdParams.ROADMAPS
    (('euclidean', 'literal'), ('corridors', 'gvd'))
    """

    METHODS: ClassVar[tuple[str, ...]] = ("euclidean", "literal")
    ROADMAPS: ClassVar[tuple[str, ...]] = ("corridors", "gvd")

    method: str = "euclidean"
    roadmap: str = "corridors"
    robot_radius: float = 0.0
    min_obstacle_area: float | None = None

    def __post_init__(self) -> None:
        check_choice(self.method, "method", self.METHODS)
        check_choice(self.roadmap, "roadmap", self.ROADMAPS)
        object.__setattr__(self, "robot_radius", check_number(self.robot_radius, "robot_radius", low=0.0))
        if self.min_obstacle_area is not None:
            object.__setattr__(self, "min_obstacle_area",
                               check_number(self.min_obstacle_area, "min_obstacle_area", low=0.0))
