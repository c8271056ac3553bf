"""A real server (``swarmtopo serve`` in a subprocess on a free loopback port): replay, kill -9 and
restart, and the live page in headless Chromium. Every wait is bounded."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import TOKEN, records
from swarmtopo.logs import write_log
from swarmtopo.server import RecordStore

httpx = pytest.importorskip("httpx2")



def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Server:
    """``swarmtopo serve`` in a subprocess; :meth:`start` waits (bounded) until /v1/health answers."""

    def __init__(self, tmp: Path) -> None:
        self.db = tmp / "live.db"
        self.token_file = tmp / "token.txt"
        self.token_file.write_text(TOKEN + "\n")
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self, timeout: float = 90.0) -> None:
        cmd = [sys.executable, "-m", "swarmtopo", "serve", "square-3", "--db", str(self.db), "--port", str(self.port),
               "--token-file", str(self.token_file), "--resolution", "0.04", "--bootstrap", "20"]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise AssertionError(f"server exited: {self.proc.stderr.read().decode() if self.proc.stderr else ''}")
            try:
                if httpx.get(self.url + "/v1/health", timeout=1.0).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.2)
        raise AssertionError("server did not start in time")

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=10)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.kill()

    def wait_map(self, n: int, timeout: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout
        health: dict = {}
        while time.monotonic() < deadline:
            health = httpx.get(self.url + "/v1/health", timeout=5.0).json()
            if health["map_records"] >= n:
                return health
            time.sleep(0.1)
        raise AssertionError(f"map did not reach {n} records: {health}")


@pytest.fixture
def server(tmp_path):
    s = Server(tmp_path)
    s.start()
    yield s
    s.stop()


def _post(server: Server, rows: list[dict]) -> httpx.Response:
    return httpx.post(server.url + "/v1/records", content=json.dumps(rows), timeout=10.0,
                      headers={"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"})


def _children(pid: int) -> list[int]:
    """The pids of the processes whose parent is `pid` (Linux /proc)."""
    if not Path("/proc").is_dir():
        pytest.skip("needs /proc")
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _wait_gone(pids: list[int], timeout: float) -> None:
    """Wait (bounded) until every process of `pids` has ended (gone, or a zombie nobody reaped)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        alive = []
        for pid in pids:
            try:
                state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if state != "Z":
                alive.append(pid)
        if not alive:
            return
        time.sleep(0.2)
    raise AssertionError(f"processes {alive} outlived the server killed with -9")


def test_replay_cli_then_kill_9_and_restart(server, log, tmp_path):
    path = tmp_path / "log.csv"
    write_log(log, path)
    cmd = [sys.executable, "-m", "swarmtopo", "replay", str(path), "--to", server.url, "--rate", "0", "--batch", "50",
           "--token-file", str(server.token_file)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"{len(log)} accepted" in done.stdout
    server.wait_map(len(log))
    summary = httpx.get(server.url + "/v1/map", timeout=10.0).json()
    refresher = _children(server.proc.pid)
    assert refresher, "the map's refresher runs in a process of its own"
    server.kill()
    _wait_gone(refresher, timeout=20.0)  # the refresher ends with the server, not left behind
    keys = RecordStore(server.db).keys()
    assert len(keys) == len(log)
    server.start()
    health = server.wait_map(len(log))
    assert health["records"] == len(log)
    again = httpx.get(server.url + "/v1/map", timeout=10.0).json()
    for key in ("n_obstacles", "barcode", "verdict", "agvd", "grid"):
        assert again[key] == summary[key], key
    # a second server on the same database is refused in one line (exit 2), the first one serves on
    second = subprocess.run([sys.executable, "-m", "swarmtopo", "serve", "square-3", "--db", str(server.db),
                             "--port", str(_free_port())], capture_output=True, text=True, timeout=120)
    assert second.returncode == 2 and "Traceback" not in second.stderr
    assert second.stderr.count("\n") == 1 and "no other server is using" in second.stderr, second.stderr
    assert httpx.get(server.url + "/v1/health", timeout=5.0).status_code == 200
    # a replay resent adds nothing
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "0 accepted" in done.stdout


@pytest.mark.browser
def test_live_page_loads_and_updates_after_a_post(headless_chrome, server, log, tmp_path):
    rows = records(log)
    half = len(rows) // 2
    assert _post(server, rows[:half]).status_code == 200
    server.wait_map(half)
    driver = headless_chrome()
    driver.get(server.url + "/")
    assert driver.title == "swarmtopo live map"

    def wait_for(records: int, timeout: float = 30.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            shown = driver.execute_script("return document.body.dataset.records || '0'")
            if int(shown) >= records:
                return str(driver.execute_script("return document.body.dataset.version"))
            time.sleep(0.2)
        raise AssertionError(f"page did not show {records} records")

    first = wait_for(half)
    size = driver.execute_script("const c = document.getElementById('p_free'); return [c.width, c.height];")
    assert size[0] > 1 and size[1] > 1
    rows_shown = driver.execute_script("return document.querySelectorAll('#robots tbody tr').length")
    assert rows_shown == len(np.unique(log.robot[np.isin(np.arange(len(log)), np.arange(half))]))
    assert _post(server, rows[half:]).status_code == 200
    second = wait_for(len(rows))
    assert second != first
    verdict = driver.find_element("id", "verdict").text
    assert verdict.startswith("verdict:")
    errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    assert not errors, f"console errors: {errors}"
