"""The topological map as a graph: roadmap construction, pruning, export and planning.

The AGVD cell set becomes a :class:`networkx.MultiGraph` whose nodes are the junctions and
endpoints of the set and whose edges are the chains of cells between them, stored as polylines
in metres with their length and clearance. Since the AGVD has one hole per obstacle, the graph's
cycle rank ``E - V + C`` equals the number of obstacles ``N_O``, and its simple paths between two
points give the distinct ways around the obstacles (paper Sec. I: "since GVDs are graphs,
standard graph search algorithms can be used for planning"). Drawing a map is
``swarmtopo.plot.plot_topomap``.

Public names::

    TopoMap                         # graph + map; .load(OUT), .plan(...), .write(OUT)
    build_graph(agvd, obstacles, grid)  -> MultiGraph
    prune(graph, *, min_length=0, corner_spurs=True)
    restrict_clearance(graph, robot_radius)   # keep the edges a robot of that radius fits along
    cycle_rank(graph), graph_cells(graph), edge_polyline(graph, u, v, key)
    ClearanceField(occupied, grid)  # exact clearance (the collision check)
    PlannedPath, PlanResult         # planning results
    obstacle_rays, signature, reduce_word, crossings   # homotopy signatures
    write_graph_files, read_graph, graph_to_json, graph_from_json, graph_to_geojson,
    graph_from_geojson, write_graphml, read_graphml, write_topomap,
    obstacle_polygons, round_floats, simplify_polyline   # GeoJSON helpers
"""

from ._clearance import ClearanceField
from ._edit import cycle_rank, edge_polyline, graph_cells
from ._export import (
    FILE_NAMES,
    GEOJSON_FRAME,
    graph_from_geojson,
    graph_from_json,
    graph_to_geojson,
    graph_to_json,
    obstacle_polygons,
    read_graph,
    read_graphml,
    round_floats,
    simplify_polyline,
    write_graph_files,
    write_graphml,
)
from ._graph import build_graph
from ._homotopy import Rays, crossings, obstacle_rays, reduce_word, signature
from ._plan import PlannedPath, PlanResult
from ._prune import prune, restrict_clearance, spurs
from ._topomap import TopoMap, write_topomap

__all__ = [
    "ClearanceField",
    "FILE_NAMES",
    "GEOJSON_FRAME",
    "PlanResult",
    "PlannedPath",
    "Rays",
    "TopoMap",
    "build_graph",
    "crossings",
    "cycle_rank",
    "edge_polyline",
    "graph_cells",
    "graph_from_geojson",
    "graph_from_json",
    "graph_to_geojson",
    "graph_to_json",
    "obstacle_polygons",
    "obstacle_rays",
    "prune",
    "read_graph",
    "read_graphml",
    "reduce_word",
    "restrict_clearance",
    "round_floats",
    "signature",
    "simplify_polyline",
    "spurs",
    "write_graph_files",
    "write_graphml",
    "write_topomap",
]
