"""Fuzz target: NPZ robot logs (``read_log`` on ``*.npz``): the zip and .npy headers."""

from __future__ import annotations

import io

import numpy as np
from _harness import WORK, checked, main

from swarmtopo.logs import read_log


def _seed(compressed: bool) -> bytes:
    buf = io.BytesIO()
    cols = {c: np.arange(3.0) * 0.1 for c in ("t", "x", "y", "var_x", "cov_xy", "var_y")}
    (np.savez_compressed if compressed else np.savez)(buf, robot=np.zeros(3, np.int64), metadata=np.array("{}"),
                                                      **cols)
    return buf.getvalue()


def one_input(data: bytes) -> None:
    path = WORK / "log.npz"
    path.write_bytes(data)
    checked(lambda: read_log(path))


if __name__ == "__main__":
    main(one_input, [_seed(False), _seed(True)])
