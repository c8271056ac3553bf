"""Fuzz target: domain YAML files (shapes and map_server, with a small PGM beside them)."""

from __future__ import annotations

from _harness import WORK, checked, main

from swarmtopo.domain import load_domain

SEEDS = [b"name: d\nwidth: 2.0\nheight: 2.0\nobstacles:\n  - rectangle: [0.3, 0.3, 0.7, 0.8]\n"
         b"  - circle: {center: [1.4, 0.6], radius: 0.2}\n  - polygon: [[0.9, 1.2], [1.6, 1.3], [1.2, 1.7]]\n",
         b"image: map.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
         b"free_thresh: 0.196\n"]


def one_input(data: bytes) -> None:
    (WORK / "map.pgm").write_bytes(b"P5\n4 4\n255\n" + bytes(range(200, 216)))
    path = WORK / "domain.yaml"
    path.write_bytes(data)
    checked(lambda: load_domain(path))


if __name__ == "__main__":
    main(one_input, SEEDS)
