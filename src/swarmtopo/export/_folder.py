"""``export_folder``: the ROS/Nav2 files of a build's output folder."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from .._validate import check_choice, check_number
from ..grid import Grid
from ..outputs import load_maps, load_summary, state_map
from ..topomap import GEOJSON_FRAME, TopoMap, graph_to_geojson, obstacle_polygons
from ._costmap import nav2_costmap
from ._map_server import TRINARY_THRESHOLDS, map_yaml, write_map_server, write_pgm, write_text
from ._route import route_graph

__all__ = ["FORMATS", "EXPORT_DIR", "export_folder"]

#: The export formats of ``swarmtopo export``.
FORMATS: tuple[str, ...] = ("map_server", "nav2-route", "costmap", "geojson")
#: Default destination inside the output folder.
EXPORT_DIR = "export"


def _json_text(doc: object) -> str:
    return json.dumps(doc, allow_nan=False, separators=(",", ":"))


def _costmap_files(out: Path, dest: Path, *, robot_radius: float, inflation_radius: float,
                   cost_scaling_factor: float) -> list[Path]:
    summary = load_summary(out)
    grid = Grid.from_dict(summary["grid"])
    state = state_map(load_maps(out, required=(), summary=summary))
    cost = nav2_costmap(state, grid.resolution, robot_radius=robot_radius, inflation_radius=inflation_radius,
                        cost_scaling_factor=cost_scaling_factor)
    meta = map_yaml("costmap.pgm", grid, mode="raw", thresholds=TRINARY_THRESHOLDS)
    header = (f"# Nav2 costmap values (0 free .. 252 decay, 253 inscribed, 254 lethal, 255 unknown);\n"
              f"# robot_radius {robot_radius} m, inflation_radius {inflation_radius} m, "
              f"cost_scaling_factor {cost_scaling_factor} 1/m\n")
    text = header + yaml.safe_dump(meta, sort_keys=False, default_flow_style=None)
    return [write_pgm(dest / "costmap.pgm", cost[::-1]), write_text(dest / "costmap.yaml", text)]


def export_folder(out_dir: str | Path, fmt: str, dest: str | Path | None = None, *,
                  segment_length: float | None = None, robot_radius: float = 0.0,
                  inflation_radius: float = 0.55, cost_scaling_factor: float = 10.0) -> list[Path]:
    """Write the `fmt` export of the output folder `out_dir` of ``swarmtopo build`` or ``run``.

    Parameters
    ----------
    out_dir : str or Path
        The output folder (``summary.json``, ``maps.npz``, ``topomap.json``).
    fmt : str
        ``"map_server"``: ``p_free.pgm``/``.yaml`` (``mode: scale``) and ``map.pgm``/``.yaml``
        (``trinary``, unknown where the map has unknown cells); ``"nav2-route"``:
        ``route_graph.geojson``; ``"costmap"``: ``costmap.pgm``/``.yaml``; ``"geojson"``:
        ``topomap.geojson`` with the obstacles.
    dest : str or Path, optional
        Folder to write into; default ``OUT/export``.
    segment_length : float, optional
        ``nav2-route``: intermediate nodes at most this many metres apart along long edges.
    robot_radius, inflation_radius, cost_scaling_factor : float, optional
        ``costmap``: metres, metres and 1/m (defaults 0, Nav2's 0.55 and 10).

    Returns
    -------
    list of Path
        The files written (each atomically).

    Raises
    ------
    ParameterError
        For an unknown format, a bad option, or a folder that is not a build's output.
    """
    fmt = check_choice(fmt, "format", FORMATS)
    out = Path(out_dir)
    target = out / EXPORT_DIR if dest is None else Path(dest)
    if fmt == "costmap":
        r = check_number(robot_radius, "robot_radius", low=0.0)
        inflation = check_number(inflation_radius, "inflation_radius", low=r)
        target.mkdir(parents=True, exist_ok=True)
        return _costmap_files(out, target, robot_radius=r, inflation_radius=inflation,
                              cost_scaling_factor=cost_scaling_factor)
    if fmt == "map_server":
        summary = load_summary(out)
        maps = load_maps(out, required=("p_free",), summary=summary)
        return write_map_server(target, p_free=maps["p_free"], state=state_map(maps),
                                grid=Grid.from_dict(summary["grid"]))
    tm = TopoMap.load(out)
    if fmt == "nav2-route":
        text = _json_text(route_graph(tm.graph, segment_length=segment_length, frame=GEOJSON_FRAME))
        target.mkdir(parents=True, exist_ok=True)
        return [write_text(target / "route_graph.geojson", text)]
    doc = graph_to_geojson(tm.graph, obstacles=obstacle_polygons(tm.obstacles, tm.grid))
    target.mkdir(parents=True, exist_ok=True)
    return [write_text(target / "topomap.geojson", _json_text(doc))]
