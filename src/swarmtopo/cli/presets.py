"""``swarmtopo presets``: the built-in domains."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register", "run"]

EPILOG = """example:
  swarmtopo presets
  swarmtopo run square-3 -o out/square-3     # then use one of them"""


def register(subparsers: Any) -> None:
    """Add the ``presets`` subcommand."""
    p = subparsers.add_parser(
        "presets", help="list the built-in domains",
        description="List the built-in domains (presets) with their size and number of obstacles; "
                    "every command that takes a DOMAIN accepts a preset name.", epilog=EPILOG)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print one line per preset: size, number of obstacles, description."""
    from ..domain import list_presets, load_domain  # lazy: the domains load shapely

    for name, text in list_presets().items():
        d = load_domain(name)
        print(f"{name:10s} {d.width:g} m x {d.height:g} m, {len(d.obstacles)} obstacle(s)  {text}")
    return 0
