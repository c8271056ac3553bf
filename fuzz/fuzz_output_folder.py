"""Fuzz target: output folders (``summary.json`` against the folder's ``maps.npz`` and ``topomap.json``)."""

from __future__ import annotations

from _harness import WORK, checked, main

from swarmtopo.domain import load_domain, rasterize
from swarmtopo.outputs import load_maps, load_summary
from swarmtopo.pipeline import BuildParams, build_from_occupancy, write_outputs

DOMAIN = load_domain("square-1")
OUT = write_outputs(build_from_occupancy(rasterize(DOMAIN, 0.1), BuildParams(resolution=0.1), domain=DOMAIN),
                    WORK / "out", figures=False)
SEED = (OUT / "summary.json").read_bytes()


def one_input(data: bytes) -> None:
    (OUT / "summary.json").write_bytes(data)
    checked(lambda: load_maps(OUT, summary=load_summary(OUT)))


if __name__ == "__main__":
    main(one_input, [SEED])
