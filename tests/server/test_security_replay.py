"""The rate limiter (fake clock), tokens, the loopback rule, and replay against a TestClient."""

from __future__ import annotations

import time

import numpy as np
import pytest

from conftest import TOKEN, records
from swarmtopo.errors import ParameterError
from swarmtopo.logs import RobotLog
from swarmtopo.server import RateLimiter, ReplayError, is_loopback, load_token, replay, robot_batches, serve, token_ok


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_rate_limiter_admits_whole_batches_within_the_rate():
    clock = Clock()
    lim = RateLimiter(2.0, burst=4.0, clock=clock)
    assert lim.take([(0, 3)]) == 0.0
    wait = lim.take([(0, 2)])  # 1 left, 2 asked: half a second at 2 records/s
    assert wait == pytest.approx(0.5)
    assert lim.take([(1, 4)]) == 0.0  # another robot has its own bucket
    clock.now = 0.5
    assert lim.take([(0, 1), (0, 1)]) == 0.0  # counts of one robot add up
    assert lim.take([(0, 5)]) == float("inf")  # larger than the burst: never
    with pytest.raises(ParameterError, match="rate"):
        RateLimiter(0.0)


def test_tokens_and_loopback(tmp_path):
    (tmp_path / "t").write_text(TOKEN + "\nsecond line\n")
    assert load_token(tmp_path / "t") == TOKEN
    (tmp_path / "short").write_text("abc\n")
    with pytest.raises(ParameterError, match="at least 16 characters"):
        load_token(tmp_path / "short")
    with pytest.raises(ParameterError, match="cannot read"):
        load_token(tmp_path / "missing")
    assert token_ok(f"Bearer {TOKEN}", TOKEN) and token_ok(f"bearer {TOKEN}", TOKEN)
    assert not token_ok(None, TOKEN) and not token_ok(TOKEN, TOKEN) and not token_ok("Bearer x", TOKEN)
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.4") and not is_loopback("example.org")


def test_serve_refuses_open_uploads_off_loopback(domain, tmp_path):
    with pytest.raises(ParameterError, match="loopback"):
        serve(domain, tmp_path / "x.db", host="0.0.0.0")


def test_robot_batches_number_each_robot_from_zero(log):
    batches = robot_batches(log, 7)
    for r in np.unique(log.robot):
        seqs = [x["seq"] for robot, _, b in batches if robot == r for x in b["records"]]
        assert seqs == list(range(int(np.sum(log.robot == r))))
    order = [(j, robot) for robot, j, _ in batches]
    assert order == sorted(order)


def test_replay_into_a_test_client(tmp_path, domain, params, log):
    from fastapi.testclient import TestClient

    from swarmtopo.server import make_app

    app, service = make_app(domain, tmp_path / "r.db", params=params, token=TOKEN, rate=20.0, refresh_s=0.01,
                            worker="thread")
    try:
        with TestClient(app) as client:
            part = log.__class__(log.robot[:300], log.t[:300], log.mean[:300], log.cov[:300])
            totals = replay(part, client, rate=0, batch=50, token=TOKEN, sleep=lambda s: time.sleep(min(s, 0.2)),
                            retries=200)
            assert totals["accepted"] == 300 and totals["records"] == 300
            assert service.store.count() == 300
            headers = {"Authorization": f"Bearer {TOKEN}"}
            r = client.post("/v1/records", json=records(log, range(101)), headers=headers)
            assert r.status_code == 429 and "retry-after" not in r.headers and "smaller batches" in r.json()["error"]
            with pytest.raises(ReplayError, match="401"):
                replay(part, client, rate=0, batch=50, token="wrong-token-0123456789")
    finally:
        service.close()


def test_replay_waits_as_told_after_429_and_resends():
    """Against a fake server: two 429 answers with Retry-After, then 200; the same body each time."""
    import httpx2 as httpx

    bodies: list[bytes] = []

    def handler(request: httpx.Request) -> httpx.Response:
        bodies.append(request.content)
        if len(bodies) <= 2:
            return httpx.Response(429, headers={"Retry-After": "3"}, json={"error": "rate limit"})
        return httpx.Response(200, json={"accepted": 1, "duplicates": 0, "records": 1})

    log = RobotLog(np.array([4]), np.array([0.0]), np.array([[0.5, 0.5]]), np.eye(2)[None] * 1e-4)
    waits: list[float] = []
    with httpx.Client(transport=httpx.MockTransport(handler), base_url="http://test") as client:
        totals = replay(log, client, rate=0, sleep=waits.append)
    assert waits == [3.0, 3.0] and len(set(bodies)) == 1 and totals["accepted"] == 1
    with httpx.Client(transport=httpx.MockTransport(lambda r: httpx.Response(429, headers={"Retry-After": "1"})),
                      base_url="http://test") as client, pytest.raises(ReplayError, match="gave up after 3 tries"):
        replay(log, client, rate=0, retries=2, sleep=waits.append)


def test_cli_serve_off_loopback_without_a_token_is_one_line_and_status_2(tmp_path, capsys):
    from swarmtopo.cli import main

    assert main(["serve", "square-3", "--db", str(tmp_path / "x.db"), "--host", "0.0.0.0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("swarmtopo serve: error: --host: expected a loopback address")
    assert not (tmp_path / "x.db").exists()
