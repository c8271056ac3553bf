"""Exports for ROS and Nav2: map_server maps, a Nav2 costmap, the Nav2 route graph and GeoJSON.

Public names::

    export_folder(OUT, fmt, dest=None, ...)   # the files of one format from a build's output folder
    FORMATS                                    # "map_server", "nav2-route", "costmap", "geojson"
    scale_image(p_free), trinary_image(state), map_yaml(...), write_map_server(...), write_pgm(...)
    nav2_costmap(state, resolution, *, robot_radius, inflation_radius, cost_scaling_factor=10)
    inflation_cost(distance, ...)              # Nav2's inflation-layer cost of a distance
    route_graph(graph, *, segment_length=None, frame="map")   # the nav2_route GeoJSON graph
    split_polyline(polyline, segment_length)

Private modules: ``_map_server`` (PGM + YAML in map_server's conventions), ``_costmap`` (Nav2's
inflation costs), ``_route`` (nav2_route's GeoJSON graph) and ``_folder`` (an output folder in,
files out).
"""

from ._costmap import FREE_SPACE, INSCRIBED, LETHAL, NO_INFORMATION, inflation_cost, nav2_costmap
from ._folder import EXPORT_DIR, FORMATS, export_folder
from ._map_server import (
    FREE_VALUE,
    OCCUPIED_VALUE,
    SCALE_THRESHOLDS,
    TRINARY_THRESHOLDS,
    UNKNOWN_VALUE,
    map_yaml,
    scale_image,
    trinary_image,
    write_map_server,
    write_pgm,
)
from ._route import route_graph, split_polyline

__all__ = [
    "EXPORT_DIR",
    "FORMATS",
    "FREE_SPACE",
    "FREE_VALUE",
    "INSCRIBED",
    "LETHAL",
    "NO_INFORMATION",
    "OCCUPIED_VALUE",
    "SCALE_THRESHOLDS",
    "TRINARY_THRESHOLDS",
    "UNKNOWN_VALUE",
    "export_folder",
    "inflation_cost",
    "map_yaml",
    "nav2_costmap",
    "route_graph",
    "scale_image",
    "split_polyline",
    "trinary_image",
    "write_map_server",
    "write_pgm",
]
