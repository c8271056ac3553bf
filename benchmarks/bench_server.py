"""The live server under load, and after kill -9: ``swarmtopo serve`` in a subprocess on loopback.

Not a test: it prints figures.

**Ingestion** (default): ``--clients`` robot clients (threads) each POST one record per second of
their own simulated robot (``square-3``, 200^2 cells at the default ``--resolution 0.01``) for
``--minutes``, while a reader GETs ``/v1/map`` ``--reads`` times per second. Printed: failed
requests, POST latency (p50, p99, max), read latency, and the refresh lag: the time from the
last acknowledged record until the published map holds it.
Goals (issue 13): 20 clients + 10 reads/s for 5 minutes on 2 cores, no request fails, p99 POST
latency under 100 ms, the map refreshed within 2 s of the last record.

**Crash safety** (``--crash N``): a client POSTs the swarm's records at its rate (``--clients``
robots, one record per second each, in batches of five) while the server is killed with SIGKILL
at random moments (0.2-2 s after the first answer of each restart), N times, every kill during
the upload; after each kill the database is read directly and compared with what the
server acknowledged (every acknowledged record must be there; records in flight at the kill may
be there too, unacknowledged, and are resent after the restart, idempotently). At the end the
published map is compared bitwise with a batch build of the database's records.

    .venv/bin/python benchmarks/bench_server.py [--clients 20] [--minutes 0.5] [--reads 10]
    .venv/bin/python benchmarks/bench_server.py --crash 20
"""

from __future__ import annotations

import argparse
import io
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from swarmtopo.domain import load_domain
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams, build_map
from swarmtopo.server import RecordStore, robot_batches
from swarmtopo.swarm import SimulationParams, simulate

TOKEN = "bench-token-0123456789abcdef"


class Server:
    """``swarmtopo serve square-3`` in a subprocess."""

    def __init__(self, tmp: Path, resolution: float, extra: tuple[str, ...] = ()) -> None:
        self.db, self.token_file = tmp / "bench.db", tmp / "token.txt"
        self.token_file.write_text(TOKEN + "\n")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = int(s.getsockname()[1])
        self.url = f"http://127.0.0.1:{self.port}"
        self.resolution, self.extra = resolution, extra
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self, timeout: float = 120.0) -> float:
        t0 = time.monotonic()
        self.proc = subprocess.Popen([sys.executable, "-m", "swarmtopo", "serve", "square-3", "--db", str(self.db),
                                      "--port", str(self.port), "--token-file", str(self.token_file),
                                      "--resolution", str(self.resolution), "--rate", "50", "-q", *self.extra],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while time.monotonic() - t0 < timeout:
            try:
                if httpx.get(self.url + "/v1/health", timeout=1.0).status_code == 200:
                    return time.monotonic() - t0
            except httpx.HTTPError:
                time.sleep(0.1)
        raise SystemExit("server did not start")

    def kill(self) -> None:
        assert self.proc is not None
        os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=10)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.kill()

    def health(self) -> dict[str, Any]:
        out: dict[str, Any] = httpx.get(self.url + "/v1/health", timeout=10.0).json()
        return out


def _headers() -> dict[str, str]:
    return {"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"}


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def ingestion(args: argparse.Namespace, tmp: Path) -> None:
    domain = load_domain("square-3")
    seconds = max(1, int(round(args.minutes * 60)))
    log = simulate(domain, SimulationParams(n_robots=args.clients, duration=float(seconds)), rng=0)
    batches = robot_batches(log, 1)
    per_robot: dict[int, list[dict[str, Any]]] = {}
    for robot, _, body in batches:
        per_robot.setdefault(robot, []).append(body)
    server = Server(tmp, args.resolution, ("--bootstrap", str(args.bootstrap)) if args.bootstrap else ())
    print(f"server started in {server.start():.1f} s; {args.clients} clients x 1 record/s for {seconds} s, "
          f"{args.reads} reads/s, grid {round(2 / args.resolution)}^2 cells")
    lat: list[float] = []
    reads: list[float] = []
    failures: list[str] = []
    lock = threading.Lock()
    start = time.monotonic() + 1.0
    last_ack = [0.0]

    def client(bodies: list[dict[str, Any]], offset: float) -> None:
        with httpx.Client(base_url=server.url, timeout=10.0) as c:
            for k, body in enumerate(bodies[:seconds]):
                time.sleep(max(0.0, start + offset + k - time.monotonic()))
                t0 = time.perf_counter()
                try:
                    r = c.post("/v1/records", content=json.dumps(body), headers=_headers())
                    ok = r.status_code == 200
                except httpx.HTTPError as err:
                    ok, r = False, err  # type: ignore[assignment]
                dt = time.perf_counter() - t0
                with lock:
                    lat.append(dt)
                    last_ack[0] = max(last_ack[0], time.monotonic())
                    if not ok:
                        failures.append(f"POST: {r}")

    def reader() -> None:
        with httpx.Client(base_url=server.url, timeout=10.0) as c:
            k = 0
            while time.monotonic() < start + seconds:
                time.sleep(max(0.0, start + k / args.reads - time.monotonic()))
                t0 = time.perf_counter()
                try:
                    r = c.get("/v1/map")
                    ok = r.status_code in (200, 503)
                except httpx.HTTPError as err:
                    ok, r = False, err  # type: ignore[assignment]
                with lock:
                    reads.append(time.perf_counter() - t0)
                    if not ok:
                        failures.append(f"GET: {r}")
                k += 1

    # robots are not synchronised: client i posts at i/clients s past each second
    threads = [threading.Thread(target=client, args=(b, i / args.clients)) for i, b in enumerate(per_robot.values())]
    threads += [threading.Thread(target=reader)] if args.reads > 0 else []
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    total = server.health()["records"]
    while server.health()["map_records"] < total and time.monotonic() - last_ack[0] < 60:
        time.sleep(0.02)
    lag = time.monotonic() - last_ack[0]
    server.stop()
    print(f"requests: {len(lat)} POSTs, {len(reads)} GETs; failed: {len(failures)} {failures[:3]}")
    print(f"POST latency: p50 {1e3 * _pct(lat, 50):.1f} ms, p99 {1e3 * _pct(lat, 99):.1f} ms, "
          f"max {1e3 * max(lat):.1f} ms (goal: p99 < 100 ms)")
    print(f"GET /v1/map latency: p50 {1e3 * _pct(reads, 50):.1f} ms, p99 {1e3 * _pct(reads, 99):.1f} ms")
    print(f"refresh lag after the last record: {lag:.2f} s (goal: < 2 s); {total} records in the map")


def crash(args: argparse.Namespace, tmp: Path) -> None:
    domain = load_domain("square-3")
    log = simulate(domain, SimulationParams(n_robots=args.clients, duration=600.0), rng=1)
    batches = [(r, body) for r, _, body in robot_batches(log, 5)]
    server = Server(tmp, args.resolution)
    server.start()
    acked: set[tuple[int, int]] = set()
    rng = np.random.default_rng(0)
    pos, ok_rounds, during = 0, 0, 0
    pause = 5.0 / (args.clients * 1.0)  # the swarm's rate: --clients robots, 1 record/s each, batches of 5
    for kill in range(args.crash):
        killer = threading.Timer(float(rng.uniform(0.2, 2.0)), server.kill)  # started at the first answer
        with httpx.Client(base_url=server.url, timeout=5.0) as c:
            while pos < len(batches):
                _, body = batches[pos]
                try:
                    r = c.post("/v1/records", content=json.dumps(body), headers=_headers())
                except httpx.HTTPError:
                    break  # killed: this batch is resent after the restart
                if r.status_code == 429:
                    time.sleep(float(r.headers.get("retry-after", "1")))
                    continue
                if r.status_code != 200:
                    raise SystemExit(f"server answered {r.status_code}: {r.text}")
                acked.update((x["robot"], x["seq"]) for x in body["records"])
                pos += 1
                if not killer.is_alive() and not killer.finished.is_set():
                    killer.start()
                time.sleep(pause)
        if not killer.is_alive() and not killer.finished.is_set():
            killer.start()
        killer.join()
        during += pos < len(batches)  # the kill fell while records were still being uploaded
        stored = RecordStore(server.db).keys()
        sent = acked | {(x["robot"], x["seq"]) for x in batches[min(pos, len(batches) - 1)][1]["records"]}
        good = acked <= stored <= sent
        ok_rounds += good
        print(f"kill {kill + 1}: {len(acked)} acknowledged, {len(stored)} in the database, "
              f"acknowledged <= stored <= sent: {good}")
        server.start()
    with httpx.Client(base_url=server.url, timeout=30.0) as c:
        for _, body in batches[pos:]:
            c.post("/v1/records", content=json.dumps(body), headers=_headers())
            acked.update((x["robot"], x["seq"]) for x in body["records"])
    t0 = time.monotonic()
    while server.health()["map_records"] < len(acked) and time.monotonic() - t0 < 300:
        time.sleep(0.05)
    r = httpx.get(server.url + "/v1/map/maps.npz", timeout=30.0)
    print(f"map refreshed {time.monotonic() - t0:.1f} s after the last upload, holding "
          f"{r.headers.get('x-swarmtopo-map-records')} of {len(acked)} records")
    maps = np.load(io.BytesIO(r.content))
    server.stop()
    cols = RecordStore(server.db).columns()
    db_log = RobotLog.from_columns({k: v for k, v in cols.items() if k != "seq"})
    ref = build_map(db_log, domain, BuildParams(resolution=args.resolution))
    print(f"{ok_rounds} of {args.crash} kills: every acknowledged record in the database; "
          f"{during} of {args.crash} kills fell during the upload")
    print(f"after the last restart: database = acknowledged set: {RecordStore(server.db).keys() == acked}; "
          f"map = batch build of the database (bitwise p_free and AGVD): "
          f"{bool(np.array_equal(maps['p_free'], ref.p_free) and np.array_equal(maps['agvd'], ref.agvd.mask))}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--minutes", type=float, default=0.5, help="ingestion time (the issue's target: 5)")
    ap.add_argument("--reads", type=float, default=10.0, help="GET /v1/map per second")
    ap.add_argument("--resolution", type=float, default=0.01)
    ap.add_argument("--bootstrap", type=int, default=0, metavar="B", help="serve --bootstrap B (default: its default)")
    ap.add_argument("--crash", type=int, default=0, metavar="N", help="kill -9 the server N times instead")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-server-") as tmp:
        (crash if args.crash else ingestion)(args, Path(tmp))


if __name__ == "__main__":
    main()
