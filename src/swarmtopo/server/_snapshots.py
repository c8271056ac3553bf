"""The folder of a server's published maps: one server at a time, and no leftovers after a crash."""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import IO

from ..errors import ParameterError

try:  # POSIX; elsewhere the folder is not locked
    import fcntl
except ImportError:  # pragma: no cover - not on Linux
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_NAME", "SnapshotFolder"]

#: The lock file inside the folder.
LOCK_NAME = "lock"


class SnapshotFolder:
    """The folder the refresher writes its map versions ``v0, v1, ...`` into, held by one server.

    Taking it creates the folder if it is missing, takes an exclusive lock on its ``lock`` file
    (``flock``: the system releases it when the process ends, ``kill -9`` included) and removes
    the versions a server that was killed left behind. A second server on the same folder (for
    ``swarmtopo serve``, the same database) is refused: two servers on one database would each
    map only the uploads they took.

    Parameters
    ----------
    path : str or Path
        The folder (for ``swarmtopo serve``, ``<database>.maps`` beside the database).
    owner : str
        What holds it, for the error message (the database).

    Raises
    ------
    ParameterError
        The folder is held by another server, or cannot be created or locked.
    """

    def __init__(self, path: str | Path, *, owner: str) -> None:
        self.path = Path(path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._lock: IO[str] | None = open(self.path / LOCK_NAME, "a+", encoding="utf-8")  # noqa: SIM115
        except OSError as err:
            raise ParameterError(f"{self.path}: expected a folder the server can write its maps into (for {owner}), "
                                 f"got {type(err).__name__}: {err.strerror or err}") from err
        if fcntl is not None:
            try:
                fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as err:
                self._lock.close()
                self._lock = None
                raise ParameterError(f"{owner}: expected a database no other server is using, got one whose map "
                                     f"folder {self.path} is locked by a running server") from err
        self._lock.seek(0)
        self._lock.truncate()
        self._lock.write(f"{os.getpid()}\n")
        self._lock.flush()
        self.clear()

    def clear(self) -> None:
        """Remove every map version in the folder."""
        for old in self.path.glob("v*"):
            shutil.rmtree(old, ignore_errors=True)

    def release(self) -> None:
        """Remove the map versions and the lock file, unlock, and remove the folder if it is empty."""
        if self._lock is None:
            return
        self.clear()
        (self.path / LOCK_NAME).unlink(missing_ok=True)
        self._lock.close()  # closing the file releases the flock
        self._lock = None
        with contextlib.suppress(OSError):  # something else lives there: leave it
            self.path.rmdir()
