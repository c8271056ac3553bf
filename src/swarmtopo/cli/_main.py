"""The ``swarmtopo`` parser and :func:`main`: parse arguments, run the subcommand, map errors to exit codes.

Exit status 0 on success; 2 on bad input (one line on stderr, no traceback); 130 when
interrupted; 1, quietly, when the reader of stdout has gone away (``swarmtopo ... | head``).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from .._gate import cell_budget
from .._version import __version__
from ..errors import SwarmtopoError
from . import build, evaluate, experiment, export, plan, plot_log, presets, replay, report, run, serve, simulate
from ._talk import configure_logging

__all__ = ["build_parser", "main"]

#: The subcommands, in the order ``--help`` lists them; each has ``register(subparsers)`` and ``run(args)``.
COMMANDS = (presets, simulate, plot_log, build, run, evaluate, report, export, experiment, plan, serve, replay)


class _Formatter(argparse.HelpFormatter):
    """Wraps descriptions; keeps texts with line breaks (the epilogs' examples) as written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if "\n" in text:
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit status 2, and adds some options late.

    :meth:`defer` keeps a function that adds options (those whose defaults come from the stages'
    parameter classes, which load numba and scipy) until this parser is used: ``swarmtopo --help``
    lists the subcommands without building their options, so it loads none of the stages.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)
        self._deferred: list[Callable[[argparse.ArgumentParser], None]] = []

    def defer(self, add: Callable[[argparse.ArgumentParser], None]) -> None:
        """Call ``add(self)`` before this parser parses or formats help (now, once complete)."""
        self._deferred.append(add)

    def complete(self) -> None:
        """Add the deferred options now."""
        while self._deferred:
            self._deferred.pop(0)(self)

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None) -> tuple[argparse.Namespace, list[str]]:
        self.complete()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self.complete()
        return super().format_help()

    def format_usage(self) -> str:
        self.complete()
        return super().format_usage()

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_verbosity(p: argparse.ArgumentParser, default: Any) -> None:
    """``-v``/``-q`` (before or after the subcommand)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("-v", "--verbose", action="count", default=default,
                   help="say more on stderr (-vv: debug)")
    g.add_argument("-q", "--quiet", action="store_true", default=default,
                   help="say nothing on stderr but warnings and errors (no progress bar)")


def build_parser(*, complete: bool = True) -> argparse.ArgumentParser:
    """The ``swarmtopo`` argument parser with every subcommand.

    With ``complete=False`` the subcommands' options are added only when one is parsed (what
    :func:`main` does, so that ``swarmtopo --help`` loads none of the stages).
    """
    parser = _Parser(prog="swarmtopo", description=(
        "Topological maps (approximate generalized Voronoi diagrams) of unknown environments from the "
        "uncertain odometry logs of a stochastic robot swarm."),
        epilog="example:\n  swarmtopo run arena -o out/demo     # simulate 50 robots, build the map, evaluate it\n"
               "  swarmtopo COMMAND --help            # the options of one command")
    parser.add_argument("--version", action="version", version=f"swarmtopo {__version__}")
    _add_verbosity(parser, None)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for command in COMMANDS:
        command.register(sub)
    for p in sub.choices.values():
        _add_verbosity(p, argparse.SUPPRESS)
        if complete and isinstance(p, _Parser):
            p.complete()
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser(complete=False)
    args = parser.parse_args(argv)
    configure_logging(-1 if getattr(args, "quiet", None) else int(getattr(args, "verbose", None) or 0))
    try:
        with cell_budget(getattr(args, "max_cells", None)):  # --max-cells: the budget of every grid
            status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except SwarmtopoError as err:
        print(f"swarmtopo {args.command}: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        _silence_stdout()
        return 1
    except OSError as err:
        # a failed rename (atomic writes) names the temporary file first and the target second
        name = getattr(err, "filename2", None) or getattr(err, "filename", None)
        where = f"{name}: " if name else ""
        print(f"swarmtopo {args.command}: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"swarmtopo {args.command}: interrupted", file=sys.stderr)
        return 130


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the flush at exit does not fail on the closed pipe again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout is not a real file (captured, closed)
        pass
