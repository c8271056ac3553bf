"""Benchmark of swarmtopo.simulate: robot-steps per second, and a 1,000-robot 160 s run.

Run with ``python benchmarks/bench_simulate.py``. Not a test. 1,000 robots do not fit in a
2 m square more than the 0.06 m sensing radius apart in random placement (a robot needs
about 5e-3 m^2), so the 1,000-robot runs use the 20 m ``large`` preset.
"""

from __future__ import annotations

import platform
import time

import numpy as np

from swarmtopo.domain import load_domain
from swarmtopo.swarm import SimulationParams, simulate

CASES = [
    ("square-3", 50, 160.0),
    ("square-3", 300, 40.0),
    ("large", 50, 160.0),
    ("large", 300, 40.0),
    ("large", 1000, 20.0),
]


def run(preset: str, n_robots: int, duration: float, seed: int = 0) -> tuple[float, float, int]:
    domain = load_domain(preset)
    params = SimulationParams(n_robots=n_robots, duration=duration)
    t0 = time.perf_counter()
    log = simulate(domain, params, rng=seed)
    wall = time.perf_counter() - t0
    return wall, log.nees(), params.n_steps


def main() -> None:
    print(f"# swarmtopo simulate benchmark, numpy {np.__version__}, {platform.processor() or platform.machine()}")
    simulate("square-1", SimulationParams(n_robots=5, duration=1.0), rng=0)  # warm-up (imports, caches)
    print(f"{'domain':10s} {'robots':>6s} {'sim s':>6s} {'wall s':>7s} {'robot-steps/s':>14s} {'NEES':>6s}")
    for preset, n, duration in CASES:
        wall, nees, steps = run(preset, n, duration)
        print(f"{preset:10s} {n:6d} {duration:6.0f} {wall:7.2f} {n * steps / wall:14.3g} {nees:6.2f}")
    wall, nees, steps = run("large", 1000, 160.0)
    print(f"1,000 robots x 160 s on 'large': {wall:.2f} s wall ({1000 * steps / wall:.3g} robot-steps/s, NEES {nees:.2f})")


if __name__ == "__main__":
    main()
