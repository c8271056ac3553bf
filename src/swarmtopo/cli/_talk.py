"""What the command line says while it works: logging on stderr, stage lines, the first-run compile notice.

The library never prints; the command line configures the ``swarmtopo`` logger here
(:func:`configure_logging`: ``-q`` warnings only, default one line per stage, ``-v`` more) and
writes through it. On a terminal the stages show as a tqdm bar (:mod:`._options`); without one
(a log file, CI, a pipe) each stage is one line with its time once it has finished
(:class:`StageLines`). The numba kernels are compiled once and cached (``cache=True``); while
they compile, :func:`jit_notice` says so once, and the time numba spends compiling or loading
its cache is left out of the stage times (the rule of ``timings_s``) and reported apart.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import TYPE_CHECKING

from tqdm import tqdm

if TYPE_CHECKING:  # pragma: no cover
    from ..pipeline._jit import JitClock

__all__ = ["COMPILE_NOTICE", "StageLines", "configure_logging", "jit_notice", "log_timings", "logger"]

#: The logger of the command line (the library writes nothing).
logger = logging.getLogger("swarmtopo")

COMPILE_NOTICE = ("first run: compiling the numba kernels (20-30 s, once: they are cached for the next runs; "
                  "compile time is not counted in the stage times)")


class _StderrHandler(logging.Handler):
    """Writes each record to the current ``sys.stderr`` (callers and tests may swap it), above any
    progress bar (``tqdm.write``)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            tqdm.write(self.format(record), file=sys.stderr)
            sys.stderr.flush()
        except Exception:  # logging must never break the command
            self.handleError(record)


def configure_logging(verbosity: int) -> logging.Logger:
    """Point the ``swarmtopo`` logger at stderr: `verbosity` < 0 warnings only, 0 info, > 0 debug.

    Lines read ``swarmtopo: ...``; calling it again replaces the handler (main() may run many times).
    """
    for handler in list(logger.handlers):
        if isinstance(handler, _StderrHandler):
            logger.removeHandler(handler)
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("swarmtopo: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(logging.WARNING if verbosity < 0 else logging.INFO if verbosity == 0 else logging.DEBUG)
    logger.propagate = False
    return logger


@contextmanager
def jit_notice() -> Iterator[JitClock]:
    """While active, say :data:`COMPILE_NOTICE` once if numba compiles, and time numba's compiler.

    Yields the :class:`~swarmtopo.pipeline._jit.JitClock`; at the end, when kernels were
    compiled, one more line gives the compile time.
    """
    from ..pipeline._jit import JitClock  # loads numba: only the commands that run kernels need it

    with JitClock(on_first_compile=lambda: logger.info(COMPILE_NOTICE)) as clock:
        yield clock
    if clock.compiled:
        logger.info("compiled %d numba kernel(s) in %.1f s; cached for the next runs", clock.compiled, clock.seconds)
    else:
        logger.debug("numba kernels loaded from the cache in %.2f s (not counted in the stage times)", clock.seconds)


def log_timings(timings: Mapping[str, float], what: str = "build") -> None:
    """The stage lines of a build that reports no progress (``timings_s``, after the fact)."""
    for i, (key, seconds) in enumerate(timings.items()):
        logger.info("%s %d/%d: %s %.2f s", what, i + 1, len(timings), key.replace("_", " "), seconds)


class StageLines:
    """A build's progress as one log line per finished stage: ``build 1/6: probability map 1.42 s``.

    Use as the ``progress(name, i, n)`` callback of :func:`~swarmtopo.pipeline.build_map` and
    call :meth:`close` after the build, for the last stage. The times leave out numba's
    compiler (`clock`), like ``timings_s``.
    """

    def __init__(self, what: str, clock: JitClock | None = None) -> None:
        self.what, self.clock = what, clock
        self._name: str | None = None
        self._t0 = self._jit0 = 0.0
        self._i = self._n = 0

    def _jit(self) -> float:
        return 0.0 if self.clock is None else self.clock.seconds

    def _finish(self) -> None:
        if self._name is not None:
            dt = time.perf_counter() - self._t0 - (self._jit() - self._jit0)
            logger.info("%s %d/%d: %s %.2f s", self.what, self._i + 1, self._n, self._name, dt)
            self._name = None

    def __call__(self, name: str, i: int, n: int) -> None:
        self._finish()
        self._name, self._i, self._n = name, i, n
        self._t0, self._jit0 = time.perf_counter(), self._jit()

    def close(self) -> None:
        """Log the last stage."""
        self._finish()
