"""The harness of the fuzz targets: atheris when installed, else random mutation of the seeds.

Each target defines ``one_input(data: bytes)``, which writes `data` where its parser reads and
calls the parser; a swarmtopo error (exit 2 of the CLI) is an accepted outcome, any other
exception a finding. ``FUZZ_SECONDS`` (default 60) bounds each run.
"""

from __future__ import annotations

import os
import random
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from swarmtopo.errors import SwarmtopoError

WORK = Path(tempfile.mkdtemp(prefix="swarmtopo-fuzz-"))


def checked(parse: Callable[[], object]) -> None:
    """Call `parse`; swarmtopo errors must be one short line, anything else propagates (a finding)."""
    try:
        parse()
    except SwarmtopoError as err:
        text = str(err)
        if "\n" in text.strip() or len(text) > 2000:
            raise AssertionError(f"error message of {len(text)} characters / several lines") from err


def _mutate(data: bytes, rng: random.Random) -> bytes:
    b = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        op = rng.random()
        i = rng.randrange(len(b) + 1)
        if op < 0.3 and b:
            b[min(i, len(b) - 1)] = rng.randrange(256)
        elif op < 0.5:
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        elif op < 0.7 and b:
            del b[i:i + rng.randint(1, 16)]
        elif op < 0.85:
            b[i:i] = rng.choice([b"1e308", b"nan", b"9" * 400, b"&a", b"*a", b"[" * 200, b"\x00", b",", b"\n", b'"'])
        else:
            j = rng.randrange(len(b) + 1)
            b[i:i] = b[min(i, j):max(i, j)] * rng.randint(1, 4)
    return bytes(b)


def main(one_input: Callable[[bytes], None], seeds: Sequence[bytes]) -> None:
    """Fuzz `one_input` for FUZZ_SECONDS (atheris if importable, else seeded random mutation)."""
    seconds = float(os.environ.get("FUZZ_SECONDS", "60"))
    try:
        import atheris  # optional: the fuzz extra
    except ImportError:
        atheris = None
    if atheris is not None:
        corpus = WORK / "corpus"
        corpus.mkdir(exist_ok=True)
        for k, seed in enumerate(seeds):
            (corpus / f"seed{k}").write_bytes(seed)
        # coverage feedback: instrument the bytecode of everything loaded (swarmtopo, yaml, PIL, numpy's
        # Python layer); without it libFuzzer mutates blind and keeps no corpus. The seeds run first, so
        # that numba compiles its kernels from the original bytecode (numba cannot type the probes)
        for seed in seeds:
            one_input(seed)
        atheris.instrument_all()
        atheris.Setup([sys.argv[0], f"-max_total_time={int(seconds)}", "-rss_limit_mb=1024", "-timeout=10",
                       f"-artifact_prefix={os.environ.get('FUZZ_ARTIFACTS', str(WORK))}/",
                       str(corpus)], one_input)
        atheris.Fuzz()
        return
    rng = random.Random(int(os.environ.get("FUZZ_SEED", "0")))
    end, n = time.monotonic() + seconds, 0
    while time.monotonic() < end:
        data = _mutate(rng.choice(seeds), rng)
        t0 = time.monotonic()
        one_input(data)
        if time.monotonic() - t0 > 10:
            raise AssertionError(f"input took {time.monotonic() - t0:.1f} s: {data[:200]!r}")
        n += 1
    print(f"{Path(sys.argv[0]).name}: {n} inputs in {seconds:g} s, no finding (random mutation; "
          f"install the fuzz extra for atheris)")
