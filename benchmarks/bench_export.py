"""Writing the roadmap graph and the ROS exports: seconds, against the streaming JSON encoder of version 0.x.

Prints, for one occupancy build: the roadmap graph's size, the time of ``write_graph_files``
(GraphML, node-link JSON, GeoJSON with the obstacle polygons), the JSON encoding in one call
(``json.dumps``, now) against ``json.dump`` to a file (the streaming pure-Python encoder, before)
measured in the same run, and the time of each ``swarmtopo export`` format. Not a test.

    python benchmarks/bench_export.py [--map depot.yaml] [--resolution 0.0125] [--quick]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from _timing import best  # beside this script

from swarmtopo.domain import load_domain
from swarmtopo.export import FORMATS, export_folder
from swarmtopo.pipeline import build_from_occupancy, occupancy_for, write_outputs
from swarmtopo.topomap import TopoMap, graph_to_geojson, graph_to_json, obstacle_polygons, write_graph_files

DEFAULT_MAP = Path(__file__).resolve().parents[2] / "shared" / "maps" / "depot.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--map", default=str(DEFAULT_MAP), help="map_server YAML (default shared/maps/depot.yaml)")
    ap.add_argument("--resolution", type=float, default=0.0125, help="cell side [m] (default 0.0125: 1228 x 2416)")
    ap.add_argument("--quick", action="store_true", help="the map's own pixels (a few seconds)")
    args = ap.parse_args()
    domain = load_domain(args.map)
    result = build_from_occupancy(occupancy_for(domain, None if args.quick else args.resolution), domain=domain)
    tm = TopoMap.from_result(result)
    g = tm.graph
    cells = sum(len(d["cells"]) for *_, d in g.edges(data=True))
    print(f"{domain.name}: grid {result.grid.shape[0]} x {result.grid.shape[1]}, roadmap {g.number_of_nodes()} nodes, "
          f"{g.number_of_edges()} edges, {cells} edge cells")
    with tempfile.TemporaryDirectory() as tmp:
        polys = obstacle_polygons(tm.obstacles, tm.grid)
        t_files = best(lambda: write_graph_files(g, tmp, obstacles=polys))
        t_poly = best(lambda: obstacle_polygons(tm.obstacles, tm.grid))
        docs = (graph_to_json(g), graph_to_geojson(g, obstacles=polys))
        t_new = best(lambda: [json.dumps(d, allow_nan=False, separators=(",", ":")) for d in docs])

        def old() -> None:
            for d in docs:
                with open(Path(tmp) / "old.json", "w") as fh:
                    json.dump(d, fh, allow_nan=False)

        t_old = best(old)
        print(f"write_graph_files (3 files, {len(polys)} obstacle polygons): {t_files:.3f} s; "
              f"obstacle polygons {t_poly:.3f} s")
        print(f"JSON encoding of topomap.json + topomap.geojson: {t_new:.3f} s (json.dumps) against "
              f"{t_old:.3f} s (json.dump, before): {t_old / t_new:.1f}x")
        out = Path(tmp) / "build"
        write_outputs(result, out, figures=False)
        for fmt in FORMATS:
            t = best(lambda fmt=fmt: export_folder(out, fmt, Path(tmp) / fmt), repeat=1)
            print(f"export --format {fmt}: {t:.3f} s")


if __name__ == "__main__":
    main()
