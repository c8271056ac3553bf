"""``swarmtopo serve DOMAIN --db PATH``: the live mapping server (extra ``server``: FastAPI, uvicorn)."""

from __future__ import annotations

import argparse
from typing import Any

from ._options import add_build_options, build_params
from ._talk import logger

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo serve arena --db arena.db                          # http://127.0.0.1:8000/ (live page), /docs (API)
  swarmtopo serve arena --db arena.db --token-file token.txt --host 0.0.0.0 --port 8080
  swarmtopo replay log.csv --to http://127.0.0.1:8000 --rate 5   # stream a saved log into it"""


def register(subparsers: Any) -> None:
    """Add the ``serve`` subcommand."""
    p = subparsers.add_parser(
        "serve", help="serve a live map: robots POST records, the map updates (HTTP API + live page)",
        description="Run the central server of the paper: robots (or 'swarmtopo replay') POST their records to "
                    "/v1/records; each accepted record is committed to the SQLite database --db before the "
                    "answer; the map is kept current incrementally and served at /v1/map, /v1/map/maps.npz, "
                    "/v1/map/topomap.geojson, /v1/plan and on a live page at /. A restart rebuilds the map "
                    "from the database.", epilog=EPILOG)
    p.add_argument("domain", metavar="DOMAIN|PRESET", help="domain YAML, map_server YAML or preset name")
    p.add_argument("--db", metavar="PATH", required=True, help="SQLite database of the records (created if missing)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    p.add_argument("--token-file", metavar="FILE",
                   help="file whose first line is the bearer token uploads need (required off loopback)")
    p.add_argument("--read-token", action="store_true", help="reads need the token too (default: open reads)")
    p.add_argument("--rate", type=float, default=50.0, metavar="R",
                   help="records per second per robot, bursts of 5 s worth (default 50); more: 429")
    p.add_argument("--max-body", type=int, default=1_000_000, metavar="BYTES",
                   help="largest upload body (default 1000000); larger: 413")
    add_build_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Serve until interrupted."""
    from ..domain import load_domain  # lazy (as every stage import here): the stages load numba and scipy
    from ..server import serve  # lazy: FastAPI and uvicorn load only when serving

    domain = load_domain(args.domain)

    def ready() -> None:
        logger.warning("serving %s on http://%s:%d/ (records in %s; Ctrl-C stops)", domain.name, args.host, args.port,
                       args.db)

    serve(domain, args.db, host=args.host, port=args.port, token_file=args.token_file, read_token=args.read_token,
          params=build_params(args), rate=args.rate, max_body=args.max_body, on_ready=ready)
    return 0
