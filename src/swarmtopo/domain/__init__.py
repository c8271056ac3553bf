"""Domains: shapes YAML files, ROS map_server maps, built-in presets and rasterisation.

The public names are::

    load_domain(spec) -> Domain          # preset name, shapes YAML or map_server YAML
    rasterize(domain, resolution) -> OccupancyGrid
    domain_grid(domain, resolution) -> Grid
    list_presets() -> {name: description}
"""

from ._load import list_presets, load_domain, parse_map_server, parse_shapes, preset_path
from ._model import Circle, Domain, Polygon, RasterMap, Rectangle, nice_resolution
from ._raster import OccupancyGrid, domain_grid, rasterize

__all__ = [
    "Circle",
    "Domain",
    "OccupancyGrid",
    "Polygon",
    "RasterMap",
    "Rectangle",
    "domain_grid",
    "list_presets",
    "load_domain",
    "nice_resolution",
    "parse_map_server",
    "parse_shapes",
    "preset_path",
    "rasterize",
]
