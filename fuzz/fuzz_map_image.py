"""Fuzz target: map_server images (PGM and PNG headers, sizes and pixel data)."""

from __future__ import annotations

import io

from _harness import WORK, checked, main
from PIL import Image

from swarmtopo.domain import load_domain

YAML = b"image: map.img\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


def _png() -> bytes:
    buf = io.BytesIO()
    Image.new("L", (6, 5), 230).save(buf, format="PNG")
    return buf.getvalue()


def one_input(data: bytes) -> None:
    (WORK / "map.yaml").write_bytes(YAML)
    (WORK / "map.img").write_bytes(data)
    checked(lambda: load_domain(WORK / "map.yaml"))


if __name__ == "__main__":
    main(one_input, [b"P5\n4 4\n255\n" + bytes(range(200, 216)), _png()])
