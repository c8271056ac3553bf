"""Fuzz target: CSV robot logs (``read_log`` on ``*.csv``)."""

from __future__ import annotations

from _harness import WORK, checked, main

from swarmtopo.logs import read_log

SEEDS = [b"# swarmtopo {\"seed\": 1}\nrobot,t,x,y,var_x,cov_xy,var_y\n0,0,1,1,0.01,0,0.01\n0,1,1.2,1,0.02,0.001,0.02\n",
         b'"robot","t","x","y","var_x","cov_xy","var_y","true_x","true_y"\n1,0,0.5,0.5,0,0,0,0.5,0.5\n']


def one_input(data: bytes) -> None:
    path = WORK / "log.csv"
    path.write_bytes(data)
    checked(lambda: read_log(path))


if __name__ == "__main__":
    main(one_input, SEEDS)
