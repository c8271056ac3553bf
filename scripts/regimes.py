"""Run the regime sweep (the shipped ``regimes`` experiment) and print its report table.

Every seed gets a random domain and one random regime (robots, duration, speed); each run is
simulated, built with the default build and evaluated (see ``swarmtopo experiment --list`` and
the docstring of :mod:`swarmtopo.experiment`). The table, with Wilson 95 % intervals, goes to
stdout and to ``OUT/results.md``; ``OUT/results.csv`` has one row per run and
``OUT/summary.csv`` the table's numbers.

    .venv/bin/python scripts/regimes.py --seeds 0:100 -o out/regimes-dev     # development seeds
    .venv/bin/python scripts/regimes.py -o out/regimes                        # held-out 13000-13199 (the file's seeds)
    .venv/bin/python scripts/regimes.py --table out/regimes/results.csv       # table of a finished run

``--seeds A:B`` runs seeds A to B-1 (default: the file's seeds). ``--table CSV`` prints the
table of an existing ``results.csv`` without running anything.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from swarmtopo.errors import SwarmtopoError
from swarmtopo.experiment import load_experiment, parse_seeds, regime_groups, regime_table, run_experiment


def _progress() -> tuple[Callable[[int, int], None] | None, Callable[[], None]]:
    """A progress bar on a terminal (``update(done, total)``, ``close()``); nothing otherwise."""
    if not sys.stderr.isatty():
        return None, lambda: None
    bars: list[Any] = []

    def update(done: int, total: int) -> None:
        if not bars:
            bars.append(tqdm(total=total, desc="regimes", unit="run", leave=False))
        bars[0].update(done - bars[0].n)

    def close() -> None:
        for bar in bars:
            bar.close()

    return update, close


def _table_of(csv_path: Path) -> str:
    with open(csv_path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return regime_table(regime_groups(rows))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--experiment", default="regimes", help="experiment file or shipped name (default: regimes)")
    ap.add_argument("--seeds", help="seeds A:B (A to B-1), a count N or a list a,b,c (default: the file's)")
    ap.add_argument("-o", "--out", default="out/regimes", help="output folder (default: out/regimes)")
    ap.add_argument("--jobs", "-j", type=int, default=None, help="worker processes (default: the available cores)")
    ap.add_argument("--table", metavar="CSV", help="print the table of an existing results.csv and exit")
    args = ap.parse_args(argv)
    try:
        if args.table:
            print(_table_of(Path(args.table)))
            return 0
        exp = load_experiment(args.experiment)
        if args.seeds:
            exp = exp.with_seeds(parse_seeds(args.seeds, name="--seeds"))
        update, close = _progress()
        t0 = time.perf_counter()
        try:
            res = run_experiment(exp, args.out, jobs=args.jobs, progress=update)
        finally:
            close()
    except (SwarmtopoError, OSError) as err:
        print(f"regimes: {err}", file=sys.stderr)
        return 2
    errors = sum(1 for r in res.rows if r.get("error"))
    print(regime_table(res.groups))
    print(f"\n{len(res.rows)} runs in {time.perf_counter() - t0:.0f} s; wrote {res.files['markdown']}, "
          f"{res.files['csv']}, {res.files['summary']}")
    if errors:
        print(f"{errors} run(s) failed with an error; see the 'error' column of {res.files['csv']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
