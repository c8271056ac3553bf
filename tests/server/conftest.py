"""Fixtures of the server tests: a small domain, a short simulated log, a running app (TestClient)."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.domain import load_domain
from swarmtopo.pipeline import BuildParams
from swarmtopo.swarm import SimulationParams, simulate

pytest.importorskip("fastapi")

TOKEN = "s3cret-token-0123456789"
H = 0.04


@pytest.fixture(scope="session")
def domain():
    return load_domain("square-3")


@pytest.fixture(scope="session")
def params():
    return BuildParams(resolution=H)


@pytest.fixture(scope="session")
def log(domain):
    return simulate(domain, SimulationParams(n_robots=30, duration=100.0), rng=7)


def records(log, idx=None):
    """The log's records as JSON objects with per-robot seq (all, or those at `idx`)."""
    cols = log.columns()
    seq = np.concatenate([np.arange(np.sum(log.robot == r)) for r in np.unique(log.robot)])
    idx = range(len(log)) if idx is None else idx
    return [{"robot": int(log.robot[i]), "seq": int(seq[i]),
             **{c: float(cols[c][i]) for c in ("t", "x", "y", "var_x", "cov_xy", "var_y")}} for i in idx]


@pytest.fixture
def app_client(tmp_path, domain, params):
    from fastapi.testclient import TestClient

    from swarmtopo.server import make_app

    app, service = make_app(domain, tmp_path / "records.db", params=params, token=TOKEN, rate=1e6,
                            refresh_s=0.01, worker="thread")
    with TestClient(app) as client:
        yield client, service
    service.close()


def stored_log(service):
    """The records in the service's database as a log (the batch build's input)."""
    from swarmtopo.logs import RobotLog

    cols = service.store.columns()
    return RobotLog.from_columns({k: v for k, v in cols.items() if k != "seq"},
                                 metadata={"domain": service.domain.to_dict(), "source": "swarmtopo serve"})


def auth():
    return {"Authorization": f"Bearer {TOKEN}"}
