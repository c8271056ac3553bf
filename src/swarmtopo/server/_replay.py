"""``swarmtopo replay``: stream a saved log into a server as its robots would have sent it."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .._validate import check_int, check_number
from ..errors import SwarmtopoError
from ..logs import RobotLog

__all__ = ["ReplayError", "replay", "robot_batches"]


class ReplayError(SwarmtopoError):
    """The server refused a batch for good (not a rate limit), or could not be reached."""


def robot_batches(log: RobotLog, batch: int) -> list[tuple[int, int, dict[str, Any]]]:
    """Every robot's records cut into JSON batches of `batch`, with per-robot ``seq`` from 0.

    Returns ``(robot, index of the batch within the robot, body)`` in the order the robots would
    send them (batch index, then robot).
    """
    out = []
    cols = log.columns()
    for r in np.unique(log.robot).tolist():
        idx = np.flatnonzero(log.robot == r)
        for j, a in enumerate(range(0, idx.size, batch)):
            part = idx[a:a + batch]
            records = [{"robot": int(r), "seq": int(s), **{c: float(cols[c][i]) for c in
                        ("t", "x", "y", "var_x", "cov_xy", "var_y")}} for s, i in zip(range(a, a + part.size), part,
                                                                                       strict=True)]
            out.append((int(r), j, {"records": records}))
    out.sort(key=lambda b: (b[1], b[0]))
    return out


def replay(log: RobotLog, client: Any, *, rate: float = 1.0, batch: int = 1, token: str | None = None,
           retries: int = 20, sleep: Callable[[float], None] = time.sleep) -> dict[str, int]:
    """POST every record of `log` to ``/v1/records`` of `client`'s server, each robot at `rate` records/s.

    Parameters
    ----------
    log : RobotLog
    client : httpx2.Client
        With ``base_url`` the server (a FastAPI ``TestClient`` works too).
    rate : float, keyword-only
        Records per second per robot (default 1); 0 sends as fast as the server answers.
    batch : int, keyword-only
        Records per request (default 1).
    token : str, optional, keyword-only
        Bearer token for the uploads.
    retries : int, keyword-only
        Tries per batch after a rate limit (429) or a connection error, waiting as told.

    Returns
    -------
    dict
        ``{"batches", "records", "accepted", "duplicates"}``.

    Raises
    ------
    ReplayError
        A batch refused with another status (the server's message), or retries exhausted.
    """
    rate = check_number(rate, "rate", low=0.0)
    batch = check_int(batch, "batch", low=1)
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    totals = {"batches": 0, "records": 0, "accepted": 0, "duplicates": 0}
    start = time.monotonic()
    for robot, j, body in robot_batches(log, batch):
        if rate > 0:
            due = start + j * batch / rate
            wait = due - time.monotonic()
            if wait > 0:
                sleep(wait)
        answer = _post(client, body, headers, retries, sleep, robot)
        totals["batches"] += 1
        totals["records"] += len(body["records"])
        totals["accepted"] += int(answer.get("accepted", 0))
        totals["duplicates"] += int(answer.get("duplicates", 0))
    return totals


def _post(client: Any, body: dict[str, Any], headers: dict[str, str], retries: int,
          sleep: Callable[[float], None], robot: int) -> dict[str, Any]:
    """One batch, retried after 429 and connection errors (the upload is idempotent)."""
    data = json.dumps(body)
    last = ""
    for _ in range(retries + 1):
        try:
            r = client.post("/v1/records", content=data, headers={**headers, "Content-Type": "application/json"})
        except OSError as err:
            last = f"{type(err).__name__}: {err}"
            sleep(0.5)
            continue
        except Exception as err:  # (httpx2's transport errors are not OSErrors)
            last = f"{type(err).__name__}: {err}"
            sleep(0.5)
            continue
        if r.status_code == 200:
            answer: dict[str, Any] = r.json()
            return answer
        if r.status_code == 429 and "retry-after" in r.headers:
            sleep(float(r.headers["retry-after"]))
            last = "rate limited"
            continue
        try:
            message = r.json().get("error", r.text)
        except ValueError:
            message = r.text
        raise ReplayError(f"replay: robot {robot}: server answered {r.status_code}: {message}")
    raise ReplayError(f"replay: robot {robot}: gave up after {retries + 1} tries: {last}")
