"""The server's guards: bearer tokens, a per-robot rate limit, and the loopback default."""

from __future__ import annotations

import hmac
import ipaddress
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from .._validate import check_number
from ..errors import ParameterError

__all__ = ["DEFAULT_HOST", "RateLimiter", "is_loopback", "load_token", "token_ok"]

#: The server binds here unless told otherwise.
DEFAULT_HOST = "127.0.0.1"


def load_token(path: str | Path) -> str:
    """The bearer token in `path` (its first line, stripped), at least 16 characters.

    Raises
    ------
    ParameterError
        If the file cannot be read or the token is too short.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f"--token-file: cannot read {path}: {err}") from err
    lines = text.strip().splitlines()
    token = lines[0].strip() if lines else ""
    if len(token) < 16:
        raise ParameterError(f"--token-file: expected a token of at least 16 characters in {path}, "
                             f"got {len(token)}")
    return token


def token_ok(header: str | None, token: str) -> bool:
    """Whether an ``Authorization`` header carries ``Bearer <token>`` (constant-time comparison)."""
    if not header:
        return False
    scheme, _, value = header.partition(" ")
    return scheme.lower() == "bearer" and hmac.compare_digest(value.strip().encode(), token.encode())


def is_loopback(host: str) -> bool:
    """Whether `host` is a loopback address or ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class RateLimiter:
    """A token bucket per robot: `rate` records per second, bursts of `burst` records.

    :meth:`take` admits a whole batch or nothing, so that a refused batch can be resent as is.

    Parameters
    ----------
    rate : float
        Records per second per robot (> 0).
    burst : float, optional
        Bucket size (default ``max(rate, 1) * 5``: five seconds of records).
    clock : callable, optional
        Seconds, monotonic (default ``time.monotonic``; tests pass a fake clock).
    """

    def __init__(self, rate: float, burst: float | None = None, *,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.rate = check_number(rate, "rate", low=0.0, low_open=True)
        self.burst = check_number(5.0 * max(self.rate, 1.0) if burst is None else burst, "burst", low=1.0)
        self._clock = clock
        self._level: dict[int, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def take(self, counts: Iterable[tuple[int, int]]) -> float:
        """Admit ``(robot, n_records)`` pairs; returns 0 if admitted, else seconds to wait (nothing taken)."""
        now = self._clock()
        with self._lock:
            levels: dict[int, float] = {}
            wait = 0.0
            total: dict[int, int] = {}
            for robot, n in counts:
                total[robot] = total.get(robot, 0) + n
            for robot, n in total.items():
                level, last = self._level.get(robot, (self.burst, now))
                level = min(self.burst, level + (now - last) * self.rate)
                levels[robot] = level - n
                if level < n:
                    wait = max(wait, (n - level) / self.rate if n <= self.burst else float("inf"))
            if wait > 0:
                return wait
            for robot, level in levels.items():
                self._level[robot] = (level, now)
        return 0.0
