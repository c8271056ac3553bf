"""``swarmtopo replay LOG --to URL``: stream a saved log into a server as its robots would."""

from __future__ import annotations

import argparse
from typing import Any

from ._options import LOG_HELP, add_topics_option

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo replay log.csv --to http://127.0.0.1:8000                     # each robot 1 record/s
  swarmtopo replay run.bag --to http://10.0.0.2:8080 --rate 0 --batch 100 --token-file token.txt"""


def register(subparsers: Any) -> None:
    """Add the ``replay`` subcommand."""
    p = subparsers.add_parser(
        "replay", help="stream a saved log into a running 'swarmtopo serve' (demos, tests)",
        description="POST every record of LOG to URL/v1/records, each robot at --rate records per second in "
                    "batches of --batch, with per-robot sequence numbers from 0 (so a replay resent adds "
                    "nothing); rate-limited batches are retried after the server's Retry-After.", epilog=EPILOG)
    p.add_argument("log", metavar="LOG", help=LOG_HELP)
    add_topics_option(p)
    p.add_argument("--to", metavar="URL", required=True, help="the server, e.g. http://127.0.0.1:8000")
    p.add_argument("--rate", type=float, default=1.0, metavar="R",
                   help="records per second per robot (default 1; 0: as fast as the server answers)")
    p.add_argument("--batch", type=int, default=1, metavar="N", help="records per request (default 1)")
    p.add_argument("--token-file", metavar="FILE", help="file with the server's bearer token")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Replay the log; print what the server accepted."""
    import httpx2 as httpx  # optional dependency (extra "server"): only replay needs an HTTP client

    from ..logs import read_log  # lazy (as every stage import here)
    from ..server import load_token, replay  # lazy: the server package

    log = read_log(args.log, topics=args.topics)
    token = load_token(args.token_file) if args.token_file else None
    with httpx.Client(base_url=args.to, timeout=30.0) as client:
        totals = replay(log, client, rate=args.rate, batch=args.batch, token=token)
    print(f"replayed {totals['records']} records of {log.n_robots} robots in {totals['batches']} requests to "
          f"{args.to}: {totals['accepted']} accepted, {totals['duplicates']} already there")
    return 0
