"""Fuzz target: experiment files (``load_experiment``)."""

from __future__ import annotations

from _harness import WORK, checked, main

from swarmtopo.experiment import load_experiment

SEEDS = [b"name: e\ndomains: [square-1]\nrobots: [5, 10]\ndurations: 20\nseeds: '0:3'\nbuild: {resolution: 0.1}\n",
         b"random_domains: {n_obstacles: [1, 3]}\nrobots: 5\ndurations: [20, 40]\nseeds: 2\nregime: per-seed\n"]


def one_input(data: bytes) -> None:
    path = WORK / "exp.yaml"
    path.write_bytes(data)
    checked(lambda: load_experiment(path))


if __name__ == "__main__":
    main(one_input, SEEDS)
