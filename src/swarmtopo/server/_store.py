"""The server's record store: SQLite in WAL mode, one row per ``(robot, seq)``, committed before any answer."""

from __future__ import annotations

import sqlite3
import threading
from pathlib import Path

import numpy as np

from ..logs import RobotLog

__all__ = ["COLUMNS", "RecordStore"]

#: The stored columns, in order: the log columns and the per-robot sequence number.
COLUMNS = ("robot", "seq", "t", "x", "y", "var_x", "cov_xy", "var_y")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS records (
    robot INTEGER NOT NULL,
    seq INTEGER NOT NULL,
    t REAL NOT NULL,
    x REAL NOT NULL,
    y REAL NOT NULL,
    var_x REAL NOT NULL,
    cov_xy REAL NOT NULL,
    var_y REAL NOT NULL,
    PRIMARY KEY (robot, seq)
) WITHOUT ROWID
"""


class RecordStore:
    """Accepted records in an SQLite database (WAL journal, ``synchronous=FULL``).

    :meth:`insert` commits before it returns, so a record the server acknowledged survives a
    crash (``kill -9``) and, with ``synchronous=FULL``, a power cut. ``(robot, seq)`` is the
    primary key: a resent record is ignored (the first copy wins).

    Parameters
    ----------
    path : str or Path
        The database file (created with its table if missing).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(str(self.path), check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute(_SCHEMA)

    def close(self) -> None:
        """Close the database."""
        with self._lock:
            self._db.close()

    def insert(self, log: RobotLog, seq: np.ndarray) -> np.ndarray:
        """Store the records of `log` with sequence numbers `seq`; returns (K,) bool, which were new.

        One transaction, committed (and synced) before returning.
        """
        rows = list(zip(log.robot.tolist(), seq.tolist(), log.t.tolist(), log.mean[:, 0].tolist(),
                        log.mean[:, 1].tolist(), log.cov[:, 0, 0].tolist(), log.cov[:, 0, 1].tolist(),
                        log.cov[:, 1, 1].tolist(), strict=True))
        new = np.zeros(len(rows), dtype=bool)
        with self._lock:
            cur = self._db.cursor()
            cur.execute("BEGIN IMMEDIATE")
            try:
                for i, row in enumerate(rows):
                    cur.execute("INSERT OR IGNORE INTO records VALUES (?, ?, ?, ?, ?, ?, ?, ?)", row)
                    new[i] = cur.rowcount == 1
                cur.execute("COMMIT")
            except BaseException:
                cur.execute("ROLLBACK")
                raise
        return new

    def count(self) -> int:
        """Number of stored records."""
        with self._lock:
            n: int = self._db.execute("SELECT COUNT(*) FROM records").fetchone()[0]
        return n

    def columns(self) -> dict[str, np.ndarray]:
        """Every stored record as named columns (:data:`COLUMNS`), sorted by robot and sequence number."""
        with self._lock:
            rows = self._db.execute(f"SELECT {', '.join(COLUMNS)} FROM records ORDER BY robot, seq").fetchall()
        table = np.asarray(rows, dtype=np.float64).reshape(-1, len(COLUMNS))
        cols = {c: table[:, j] for j, c in enumerate(COLUMNS)}
        for c in ("robot", "seq"):
            cols[c] = cols[c].astype(np.int64)
        return cols

    def keys(self) -> set[tuple[int, int]]:
        """The stored ``(robot, seq)`` pairs."""
        with self._lock:
            return {(int(r), int(s)) for r, s in self._db.execute("SELECT robot, seq FROM records")}
