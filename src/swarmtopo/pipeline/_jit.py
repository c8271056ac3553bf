"""The time numba spends compiling (or loading its cache): kept out of the stage timings.

The kernels are ``@njit(cache=True)``: the first run after an install compiles them (20-30 s
on 2 cores), the next runs load them from the cache. Either way that time is numba's, not the
stage's: :class:`JitClock` measures it through numba's event API (the ``numba:compiler_lock``
event brackets every compilation and cache load, ``numba:compile`` only real compilations), and
the builds subtract it from ``timings_s`` and report it as ``compile_s``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from types import TracebackType
from typing import Any

from numba.core import event

_register: Any = event.register  # untyped in numba
_unregister: Any = event.unregister

__all__ = ["JitClock"]


class _Relay(event.Listener):
    """A numba event listener that calls ``callback(is_start)``."""

    def __init__(self, callback: Callable[[bool], None]) -> None:
        self.callback = callback

    def on_start(self, ev: Any) -> None:
        self.callback(True)

    def on_end(self, ev: Any) -> None:
        self.callback(False)


class JitClock:
    """Seconds spent in numba's compiler while active (a re-entrant context manager).

    Parameters
    ----------
    on_first_compile : callable, optional
        Called once, when numba starts its first real compilation (a cold cache), e.g. to say
        so on stderr.

    Attributes
    ----------
    seconds : float
        Wall-clock seconds inside numba's compiler lock (compilations and cache loads), s.
    compiled : int
        Number of real compilations (cache misses).

    Examples
    --------
    >>> import numpy as np
    >>> from numba import njit
    >>> f = njit(lambda x: x + 1)
    >>> with JitClock() as clock:
    ...     _ = f(np.int64(1))
    >>> clock.compiled >= 1 and clock.seconds > 0
    True
    """

    def __init__(self, on_first_compile: Callable[[], None] | None = None) -> None:
        self.seconds = 0.0
        self.compiled = 0
        self.on_first_compile = on_first_compile
        self._depth = self._active = 0
        self._t0 = 0.0
        self._lock, self._compile = _Relay(self._on_lock), _Relay(self._on_compile)

    def _on_lock(self, start: bool) -> None:
        if start:
            if self._depth == 0:
                self._t0 = time.perf_counter()
            self._depth += 1
        else:
            self._depth -= 1
            if self._depth == 0:
                self.seconds += time.perf_counter() - self._t0

    def _on_compile(self, start: bool) -> None:
        if start:
            if self.compiled == 0 and self.on_first_compile is not None:
                self.on_first_compile()
            self.compiled += 1

    def __enter__(self) -> JitClock:
        if self._active == 0:
            _register("numba:compiler_lock", self._lock)
            _register("numba:compile", self._compile)
        self._active += 1
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._active -= 1
        if self._active == 0:
            _unregister("numba:compiler_lock", self._lock)
            _unregister("numba:compile", self._compile)
