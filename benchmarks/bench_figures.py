"""What the default figures cost on a big occupancy map (issue 10): ``build --occupancy`` with and without them.

A real map (default ``../shared/maps/depot.yaml``) is scaled up with nearest-neighbour pixels to
about N x N cells (the same corridors and obstacles, thicker), written as a map_server
PGM+YAML, and ``swarmtopo build --occupancy`` runs on it as a separate process, once with
``--no-figures`` and once with the figures. Printed: wall time, peak memory (the child's
maximum resident set, from ``os.wait4``), the time the CLI logs for the figures alone, and the
figures' share of the whole process. Nothing is asserted.

    python benchmarks/bench_figures.py --size 1000            # about a minute on 2 cores
    python benchmarks/bench_figures.py --map ../shared/maps/movingai-ost003d.yaml --size 4000   # 4074^2, < 2 GB
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_MAP = ROOT.parent / "shared" / "maps" / "depot.yaml"


def scaled_map(src: Path, size: int, folder: Path) -> Path:
    """`src` scaled so that its longer side has about `size` pixels, written into `folder`."""
    meta = yaml.safe_load(src.read_text())
    image = Image.open(src.parent / meta["image"])
    k = max(1, round(size / max(image.size)))
    big = image.resize((image.size[0] * k, image.size[1] * k), Image.NEAREST)
    big.save(folder / "big.pgm")
    meta.update(image="big.pgm", resolution=float(meta["resolution"]) / k)
    out = folder / "big.yaml"
    out.write_text(yaml.safe_dump(meta))
    return out


def run_build(map_yaml: Path, out: Path, *, figures: bool, src: Path | None = None) -> dict[str, float]:
    """Wall time [s], peak RSS [MB] and the logged figure time [s] of one ``build --occupancy`` process.

    With `src`, the package is imported from that ``src`` folder (e.g. an earlier version
    unpacked with ``git archive``).
    """
    env = dict(os.environ) if src is None else {**os.environ, "PYTHONPATH": str(src)}
    cmd = [sys.executable, "-m", "swarmtopo", "build", "--occupancy", str(map_yaml), "-o", str(out)]
    if not figures:
        cmd.append("--no-figures")
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    stdout, stderr = proc.stdout.read(), proc.stderr.read()  # type: ignore[union-attr]
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"build failed:\n{stdout}\n{stderr}")
    m = re.search(r"wrote the figures in ([\d.]+) s", stderr)
    return {"wall_s": wall, "peak_mb": usage.ru_maxrss / 1024, "figures_s": float(m.group(1)) if m else 0.0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=DEFAULT_MAP, help="map_server YAML to scale up")
    ap.add_argument("--size", type=int, default=1000, help="cells along the longer side (about)")
    ap.add_argument("--warm", action="store_true", help="one build first, unmeasured (a cold numba cache)")
    ap.add_argument("--baseline", type=Path, metavar="SRC",
                    help="also time the build with figures of the package in SRC (e.g. git archive HEAD~1 src)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        big = scaled_map(args.map, args.size, folder)
        shape = np.asarray(Image.open(folder / "big.pgm")).shape
        if args.warm:
            run_build(big, folder / "warm", figures=False)  # numba's cache, the OS file cache
        bare = run_build(big, folder / "bare", figures=False)
        full = run_build(big, folder / "full", figures=True)
        base = None if args.baseline is None else run_build(big, folder / "base", figures=True, src=args.baseline)
    print(f"{args.map.name} scaled to {shape[1]} x {shape[0]} cells")
    print(f"{'':16s}{'wall [s]':>10s}{'peak [MB]':>11s}")
    print(f"{'no figures':16s}{bare['wall_s']:10.2f}{bare['peak_mb']:11.0f}")
    print(f"{'with figures':16s}{full['wall_s']:10.2f}{full['peak_mb']:11.0f}")
    share = full["figures_s"] / full["wall_s"] if full["wall_s"] else float("nan")
    print(f"figures alone: {full['figures_s']:.2f} s, {100 * share:.0f} % of the process with figures; "
          f"with/without figures: {full['wall_s'] / bare['wall_s']:.2f}x time, "
          f"{full['peak_mb'] / bare['peak_mb']:.2f}x peak memory")
    if base is not None:
        print(f"{'baseline, figures':16s}{base['wall_s']:10.2f}{base['peak_mb']:11.0f}   "
              f"(this version: {full['wall_s'] / base['wall_s']:.2f}x its time, "
              f"{full['peak_mb'] / base['peak_mb']:.2f}x its peak memory)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
