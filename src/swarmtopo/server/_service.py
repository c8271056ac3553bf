"""The mapping service behind the HTTP API: store, incremental map, and a background refresher.

An upload is parsed and validated, checked against the rate limit, committed to the
:class:`~swarmtopo.server.RecordStore`, queued, and only then answered: the answer never waits
for the map. The refresher adds the queued records to an
:class:`~swarmtopo.pipeline.IncrementalMap` and, when they changed the score, takes a snapshot
(persistent homology, bootstrap, AGVD), writes its output folder (``summary.json``,
``maps.npz``, ``topomap.*``) and what the live page draws; reads are served from the latest
folder. The refresher runs in its own process (``worker="process"``, what ``swarmtopo serve``
uses: the map's numba and numpy work never holds the server's GIL, so uploads stay fast) or in a
thread (``worker="thread"``: quicker to start, for tests and embedding). On start the map is
rebuilt from the database.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import queue
import shutil
import tempfile
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._validate import check_choice
from ..domain import Domain
from ..pipeline import BuildParams, IncrementalMap, write_outputs
from ..topomap import TopoMap
from ._live import live_maps
from ._parse import SOURCE, parse_body
from ._security import RateLimiter
from ._snapshots import SnapshotFolder
from ._store import COLUMNS, RecordStore

__all__ = ["WORKERS", "MapService", "RateLimited", "Snapshot"]

#: Where the refresher runs.
WORKERS = ("process", "thread")


class RateLimited(Exception):
    """A batch over a robot's rate limit: ``retry_after`` seconds, or inf for a batch larger than the burst."""

    def __init__(self, retry_after: float, burst: float) -> None:
        if math.isinf(retry_after):
            message = f"rate limit: expected at most {burst:g} records of one robot per batch, got more; send smaller batches"
        else:
            message = f"rate limit: retry after {retry_after:.2f} s"
        super().__init__(message)
        self.retry_after = retry_after


@dataclass
class Snapshot:
    """One published map: its output folder, what the live page draws, and how many records it holds."""

    folder: Path
    version: int
    records: int
    made_at: float
    live: dict[str, Any]
    _topomap: TopoMap | None = field(default=None, repr=False)

    def topomap(self) -> TopoMap:
        """The roadmap of this map (loaded from its folder on first use)."""
        if self._topomap is None:
            self._topomap = TopoMap.load(self.folder)
        return self._topomap


class _Refresher:
    """The map side: adds batches, snapshots when the score changed, writes the folder."""

    def __init__(self, domain: Domain, params: BuildParams, metadata: dict[str, Any], root: Path) -> None:
        self.map = IncrementalMap(domain, params, metadata=metadata)
        self.root, self.version = root, -1

    def step(self, batches: list[dict[str, Any]]) -> dict[str, Any] | None:
        if batches:  # one batch of all that is queued: one kernel call (already validated, in order of arrival)
            self.map.add({c: np.concatenate([np.asarray(b[c]) for b in batches]) for c in COLUMNS}, source=SOURCE)
        if not self.map.changed or len(self.map) == 0:
            return None
        result = self.map.snapshot()
        self.version += 1
        folder = write_outputs(result, self.root / f"v{self.version}", figures=False)
        for old in self.root.glob("v*"):
            if old.name not in (f"v{self.version}", f"v{self.version - 1}"):
                shutil.rmtree(old, ignore_errors=True)
        return {"folder": str(folder), "version": self.version, "records": len(self.map), "made_at": time.time(),
                "live": live_maps(result)}


def _drain(inbox: Any, timeout: float) -> list[Any]:
    """Everything queued (waiting up to `timeout` s for the first item)."""
    try:
        items = [inbox.get(timeout=timeout)]
    except queue.Empty:
        return []
    while True:
        try:
            items.append(inbox.get_nowait())
        except queue.Empty:
            return items


def _refresh_loop(domain: Domain, params: BuildParams, metadata: dict[str, Any], root: str, inbox: Any,
                  outbox: Any, refresh_s: float, background: bool) -> None:
    """The refresher's loop (a thread or a process): batches in, published snapshots out; None stops it.

    In its own process (`background`) it runs at a lower priority (nice 10), so that the server's
    process gets a core for the uploads whenever it needs one, and it ends within a second of
    the server's process (killed with ``-9``, the server sends no None: the queue's pipe stays
    open, since this process holds its writing end too, so the loop checks its parent).
    """
    parent = multiprocessing.parent_process() if background else None
    if background:
        os.nice(10)
    refresher = _Refresher(domain, params, metadata, Path(root))
    while True:
        items = _drain(inbox, 1.0)
        if not items and parent is not None and not parent.is_alive():
            return  # the server is gone: nothing more will come, nobody reads the outbox
        stop = any(item is None for item in items)
        try:
            info = refresher.step([item for item in items if item is not None])
        except Exception as err:  # (a failed snapshot must not stop the service; the error is shown in /v1/health)
            info = {"error": f"{type(err).__name__}: {err}"}
        if info is not None:
            outbox.put(info)
        if stop:
            outbox.put(None)
            return
        time.sleep(refresh_s)


class MapService:
    """The state of one server: a store, the refresher of the map, the published snapshot.

    Parameters
    ----------
    domain : Domain
    params : BuildParams
    store : RecordStore
        Records already in it are loaded into the map before the service starts.
    rate : float, keyword-only
        Records per second per robot (default 50), with bursts of five seconds' worth.
    refresh_s : float, keyword-only
        Pause of the refresher after each round, seconds (default 0.05).
    metadata : dict, optional
        The log metadata snapshots report.
    worker : {"process", "thread"}, keyword-only
        Where the refresher runs (default ``"process"``).
    snapshots : str or Path, optional, keyword-only
        The folder of the published maps (:class:`~swarmtopo.server._snapshots.SnapshotFolder`:
        locked while the service runs, cleared of a killed server's maps on start, removed by
        :meth:`close`); default a new temporary folder.

    Raises
    ------
    ParameterError
        `snapshots` is held by another running service, or cannot be written.
    """

    def __init__(self, domain: Domain, params: BuildParams, store: RecordStore, *, rate: float = 50.0,
                 refresh_s: float = 0.05, metadata: dict[str, Any] | None = None, worker: str = "process",
                 snapshots: str | Path | None = None) -> None:
        worker = check_choice(worker, "worker", WORKERS)
        self.domain, self.params, self.store = domain, params, store
        self.limiter = RateLimiter(rate)
        self.checker = IncrementalMap(domain, params)  # validates uploads; holds no record
        self._warm_up()
        self._lock = threading.Lock()
        self._per_robot: Counter[int] = Counter()
        self._snapshot: Snapshot | None = None
        self.last_error: str | None = None
        self._folder = SnapshotFolder(tempfile.mkdtemp(prefix="swarmtopo-serve-") if snapshots is None else snapshots,
                                      owner=str(store.path))
        ctx = multiprocessing.get_context("spawn")
        self._inbox: Any = ctx.Queue() if worker == "process" else queue.Queue()
        self._outbox: Any = ctx.Queue() if worker == "process" else queue.Queue()
        cols = store.columns()
        self._accepted = int(cols["robot"].size)
        if self._accepted:
            self._per_robot.update(Counter(cols["robot"].tolist()))
            self._inbox.put(cols)
        args = (domain, params, dict(metadata or {}), str(self._folder.path), self._inbox, self._outbox, refresh_s,
                worker == "process")
        self._worker: Any = (ctx.Process(target=_refresh_loop, args=args, daemon=True, name="swarmtopo-refresh")
                             if worker == "process" else
                             threading.Thread(target=_refresh_loop, args=args, daemon=True, name="swarmtopo-refresh"))
        self._worker.start()
        self._listener = threading.Thread(target=self._listen, daemon=True, name="swarmtopo-publish")
        self._listener.start()

    def _warm_up(self) -> None:
        """Validate one record at the domain's centre, so that the first upload does not wait for
        the compiled kernels to load."""
        x0, y0 = self.domain.origin
        one = {"robot": [0], "seq": [0], "t": [0.0], "x": [x0 + self.domain.width / 2],
               "y": [y0 + self.domain.height / 2], "var_x": [1e-4], "cov_xy": [0.0], "var_y": [1e-4]}
        self.checker.validate(one)

    def ingest(self, body: bytes, content_type: str) -> dict[str, int]:
        """Parse, validate, rate-check and commit one upload; returns ``{accepted, duplicates, records}``.

        Raises
        ------
        LogFormatError, ParameterError
            An invalid batch (nothing is stored).
        RateLimited
            A batch over a robot's rate (nothing is stored).
        """
        cols, locate = parse_body(body, content_type)
        log, seq = self.checker.validate(cols, source=SOURCE, locate=locate)
        wait = self.limiter.take(Counter(log.robot.tolist()).items())
        if wait > 0:
            raise RateLimited(wait, self.limiter.burst)
        new = self.store.insert(log, seq)
        if new.any():
            cols = log.columns()
            self._inbox.put({"seq": seq, **{c: cols[c] for c in COLUMNS if c != "seq"}})
        with self._lock:
            self._accepted += int(new.sum())
            self._per_robot.update(Counter(log.robot[new].tolist()))
            total = self._accepted
        return {"accepted": int(new.sum()), "duplicates": int(new.size - new.sum()), "records": total}

    @property
    def accepted(self) -> int:
        """Records committed so far."""
        with self._lock:
            return self._accepted

    def records_per_robot(self) -> dict[int, int]:
        """``{robot: records committed}``."""
        with self._lock:
            return dict(sorted(self._per_robot.items()))

    @property
    def refresher_alive(self) -> bool:
        """Whether the map's refresher (thread or process) is running."""
        return bool(self._worker.is_alive())

    @property
    def snapshot(self) -> Snapshot | None:
        """The latest published map (None before the first record)."""
        return self._snapshot

    def wait_until_current(self, timeout: float = 60.0) -> Snapshot | None:
        """Wait (at most `timeout` s) until the published map holds every committed record."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            snap = self._snapshot
            if self.accepted == 0 or (snap is not None and snap.records >= self.accepted):
                return snap
            time.sleep(0.02)
        return self._snapshot

    def _listen(self) -> None:
        """Publish what the refresher sends."""
        while True:
            info = self._outbox.get()
            if info is None:
                return
            if "error" in info:
                self.last_error = info["error"]
                continue
            self._snapshot = Snapshot(Path(info["folder"]), info["version"], info["records"], info["made_at"],
                                      info["live"])

    def close(self) -> None:
        """Stop the refresher, close the store, remove the snapshot folders."""
        self._inbox.put(None)
        self._worker.join(timeout=60.0)
        if isinstance(self._worker, multiprocessing.process.BaseProcess) and self._worker.is_alive():
            self._worker.terminate()
        self._listener.join(timeout=5.0)
        self.store.close()
        self._folder.release()
