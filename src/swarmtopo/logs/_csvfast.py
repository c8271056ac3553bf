"""The fast path of the CSV reader: a compiled tokenizer and a correctly rounded decimal parser.

:func:`parse_block` reads a block of ``ncols`` comma-separated fields per line (ASCII, no
quotes, no comments, ``\\n`` line ends, empty lines skipped) and parses the wanted columns. A
number is digits with an optional point and exponent; its value is exactly what ``float()``
gives: Clinger's fast path when the mantissa and the power of ten are both exact doubles, else
the Eisel-Lemire algorithm (as in Go's ``strconv``) on a table of 128-bit powers of ten rounded
down. Each token the kernel cannot decide for certain (more than 19 significant digits, an
ambiguous product, a subnormal or overflowing result, any other spelling: ``nan``, ``1_000``,
a blank field) is handed back and read by ``float()`` itself; one that ``float()`` refuses, or a
line of another shape, sends the whole block to the caller's exact path, which names the line.
So the values never differ from ``float()``'s.

The block is cut at line ends into one chunk a numba thread (``numba.get_num_threads()``, a
single chunk under 256 KiB), parsed in parallel without the GIL, each chunk into rows of its own
(room for its most records), then moved together in place, its line numbers counted from the
block's start: values and lines do not depend on the cut. Digits are read 8 at a time (SWAR, as
in fast_float), the 128-bit products are one native multiply, and the per-field kernels take
their arrays without reference counting.
"""

from __future__ import annotations

import sys
from typing import Any

import numba
import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import njit, prange, types
from numba.cpython.unsafe.numbers import leading_zeros
from numba.extending import intrinsic

__all__ = ["parse_block"]


# The kernels called once a field or a byte take the caller's arrays without reference counting
# (numba's `_nrt=False`, as its own string helpers do): they allocate nothing and keep no array,
# and the atomic counts cost half the parse time otherwise.
_NO_NRT: dict[str, Any] = {"_nrt": False}


def _powers_of_ten() -> np.ndarray:
    """(651, 2) uint64 [hi, lo]: 10**q for q in [-342, 308], normalised to 128 bits and rounded down."""
    rows = []
    for q in range(-342, 309):
        if q >= 0:
            m = 10**q
            shift = m.bit_length() - 128
            v = m >> shift if shift > 0 else m << -shift
        else:
            d = 10**-q
            b = d.bit_length() + 127
            v = (1 << b) // d
            if v >= 1 << 128:
                v >>= 1
            while v < 1 << 127:
                b += 1
                v = (1 << b) // d
        rows.append((v >> 64, v & (2**64 - 1)))
    return np.array(rows, dtype=np.uint64)


_POW10 = _powers_of_ten()
_MIN_EXP10 = -342
_EXACT = np.array([10.0**i for i in range(23)])
_LITTLE = sys.byteorder == "little"  # the 8-digit loads read the bytes little-endian


def _mul64_typer(typingctx: Any, a: Any, b: Any) -> Any:  # pragma: no cover - compiled
    """The 128-bit product of two uint64 as (hi, lo): one native multiply."""
    sig = types.UniTuple(types.uint64, 2)(types.uint64, types.uint64)  # type: ignore[no-untyped-call]

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        i128 = ir.IntType(128)
        prod = builder.mul(builder.zext(args[0], i128), builder.zext(args[1], i128))
        lo = builder.trunc(prod, ir.IntType(64))
        hi = builder.trunc(builder.lshr(prod, ir.Constant(i128, 64)), ir.IntType(64))
        return context.make_tuple(builder, signature.return_type, (hi, lo))

    return sig, codegen


def _load8_typer(typingctx: Any, ary: Any, i: Any) -> Any:  # pragma: no cover - compiled
    """The 8 bytes ``ary[i:i + 8]`` of a uint8 array as one little-endian uint64 (an unaligned load)."""
    sig = types.uint64(ary, i)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        ptr = builder.bitcast(builder.gep(data, [args[1]]), ir.IntType(64).as_pointer())
        return builder.load(ptr, align=1)

    return sig, codegen


def _as_float_typer(typingctx: Any, bits: Any) -> Any:  # pragma: no cover - compiled
    """The float64 whose IEEE 754 bits are the uint64 `bits`."""
    sig = types.float64(types.uint64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


# numba intrinsics, called only from compiled code (typed Any: mypy sees the typing functions)
_mul64: Any = intrinsic(_mul64_typer)
_load8: Any = intrinsic(_load8_typer)
_as_float: Any = intrinsic(_as_float_typer)
_clz: Any = leading_zeros


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _eight_digits(buf: np.ndarray, i: int, n: int) -> int:  # pragma: no cover - compiled
    """The value of the 8 digits at `i` (SWAR, as in fast_float), or -1 when they are not 8 digits."""
    if not _LITTLE or i + 8 > n:
        return -1
    v = _load8(buf, i)
    if ((v + np.uint64(0x4646464646464646)) | (v - np.uint64(0x3030303030303030))) \
            & np.uint64(0x8080808080808080):
        return -1
    v = v - np.uint64(0x3030303030303030)
    v = v * np.uint64(10) + (v >> np.uint64(8))
    mask = np.uint64(0x000000FF000000FF)
    v = ((v & mask) * np.uint64(0x000F424000000064)
         + ((v >> np.uint64(16)) & mask) * np.uint64(0x0000271000000001)) >> np.uint64(32)
    return int(v & np.uint64(0xFFFFFFFF))


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _digits(buf: np.ndarray, i: int, n: int, man: np.uint64) -> tuple[np.uint64, int]:  # pragma: no cover
    """`man` followed by the digits at `i` (8 at a time while it can; wrapping past 19 digits), and where they end."""
    while True:
        d8 = _eight_digits(buf, i, n)
        if d8 < 0:
            break
        man = man * np.uint64(100000000) + np.uint64(d8)
        i += 8
    while i < n and 48 <= buf[i] <= 57:
        man = man * np.uint64(10) + np.uint64(buf[i] - 48)
        i += 1
    return man, i


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _eisel_lemire(man: np.uint64, exp10: int, neg: bool) -> tuple[float, bool]:  # pragma: no cover
    """Go's ``eiselLemire64``: the double nearest ``man * 10**exp10``, or ok=False when unsure."""
    one = np.uint64(1)
    table = _POW10  # a global: a constant of the compiled code
    if exp10 < _MIN_EXP10 or exp10 > _MIN_EXP10 + table.shape[0] - 1:
        return 0.0, False
    clz = int(_clz(man))
    man = man << np.uint64(clz)
    ret_exp2 = np.int64(((217706 * exp10) >> 16) + 64 + 1023 - clz)
    row = exp10 - _MIN_EXP10
    x_hi, x_lo = _mul64(man, table[row, 0])
    if (x_hi & np.uint64(0x1FF)) == np.uint64(0x1FF) and x_lo + man < man:
        y_hi, y_lo = _mul64(man, table[row, 1])
        merged_hi, merged_lo = x_hi, x_lo + y_hi
        if merged_lo < x_lo:
            merged_hi += one
        if (merged_hi & np.uint64(0x1FF)) == np.uint64(0x1FF) and merged_lo + one == np.uint64(0) \
                and y_lo + man < man:
            return 0.0, False
        x_hi, x_lo = merged_hi, merged_lo
    msb = x_hi >> np.uint64(63)
    ret_mantissa = x_hi >> (msb + np.uint64(9))
    ret_exp2 -= np.int64(1) ^ np.int64(msb)
    if x_lo == np.uint64(0) and (x_hi & np.uint64(0x1FF)) == np.uint64(0) and (ret_mantissa & np.uint64(3)) == one:
        return 0.0, False
    ret_mantissa += ret_mantissa & one
    ret_mantissa >>= one
    if (ret_mantissa >> np.uint64(53)) > np.uint64(0):
        ret_mantissa >>= one
        ret_exp2 += 1
    if ret_exp2 <= 0 or ret_exp2 >= 0x7FF:
        return 0.0, False
    bits = (ret_mantissa & np.uint64(0xFFFFFFFFFFFFF)) | (np.uint64(ret_exp2) << np.uint64(52))
    if neg:
        bits |= np.uint64(0x8000000000000000)
    return _as_float(bits), True


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _number(buf: np.ndarray, i: int, n: int) -> tuple[float, int]:  # pragma: no cover
    """The number of the field starting at `i`: (value, position of the ',' or line end after it).

    Spaces and tabs around it are skipped. The position is -1 when the field is not a plain
    number or its value cannot be decided here for certain. Leading zeros are skipped first, so
    the digit loops carry no per-digit test but the digit one; more than 19 significant digits
    (the mantissa wrapped) are refused after the loops.
    """
    while i < n and (buf[i] == 32 or buf[i] == 9):
        i += 1
    neg = False
    if i < n and (buf[i] == 45 or buf[i] == 43):  # '-' '+'
        neg = buf[i] == 45
        i += 1
    first = i
    while i < n and buf[i] == 48:  # leading zeros of the integer part
        i += 1
    sig = i
    man, i = _digits(buf, i, n, np.uint64(0))
    digits = i - sig
    seen = i - first
    exp10 = 0
    if i < n and buf[i] == 46:  # '.'
        i += 1
        frac = i
        if digits == 0:
            while i < n and buf[i] == 48:  # leading zeros of the fraction: only the exponent moves
                i += 1
        sig = i
        man, i = _digits(buf, i, n, man)
        digits += i - sig
        seen += i - frac
        exp10 = frac - i
    if seen == 0 or digits > 19:
        return 0.0, -1
    if i < n and (buf[i] == 101 or buf[i] == 69):  # 'e' 'E'
        i += 1
        eneg = False
        if i < n and (buf[i] == 45 or buf[i] == 43):
            eneg = buf[i] == 45
            i += 1
        e = 0
        k = 0
        while i < n and 48 <= buf[i] <= 57:
            e = e * 10 + (buf[i] - 48)
            k += 1
            if k > 5:
                return 0.0, -1
            i += 1
        if k == 0:
            return 0.0, -1
        exp10 += -e if eneg else e
    while i < n and (buf[i] == 32 or buf[i] == 9):
        i += 1
    if i < n and buf[i] != 44 and buf[i] != 10:
        return 0.0, -1
    if man == np.uint64(0):
        return (-0.0 if neg else 0.0), i
    v, stop = _decide(man, exp10, neg, i)
    return v, stop


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _decide(man: np.uint64, exp10: int, neg: bool, i: int) -> tuple[float, int]:  # pragma: no cover - compiled
    """The double nearest ``man * 10**exp10`` (man > 0) and `i`, or position -1 when unsure."""
    two53 = np.uint64(9007199254740992)
    ten = np.uint64(10)
    if (man > two53 or exp10 < -22 or exp10 > 22) and man % ten == np.uint64(0):
        while man % ten == np.uint64(0):  # 12.50 is 125e-1: Clinger's path more often
            man = man // ten
            exp10 += 1
    if man <= two53 and -22 <= exp10 <= 22:  # Clinger: both exact, one rounding
        v = float(man)
        v = v * _EXACT[exp10] if exp10 >= 0 else v / _EXACT[-exp10]
        return (-v if neg else v), i
    v, ok = _eisel_lemire(man, exp10, neg)
    return v, (i if ok else -1)


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _skip(buf: np.ndarray, i: int, n: int) -> int:  # pragma: no cover - compiled
    """The position of the ',' or line end that ends the field at `i`; -1 for a byte the fast path leaves alone."""
    while i < n:
        c = buf[i]
        if c == 44 or c == 10:
            return i
        if c >= 128 or c == 35 or c == 34 or c == 13 or c == 11 or c == 12 or 28 <= c <= 30:
            return -1  # non-ASCII, '#', '"', other line breaks: the exact path's business
        i += 1
    return i


@njit(cache=True, **_NO_NRT)  # type: ignore[untyped-decorator]  # mypy cannot see through the options dict
def _parse_range(buf: np.ndarray, i: int, n: int, row: int, end_row: int, line: int, ncols: int,
                 want: np.ndarray, out: np.ndarray, lines: np.ndarray,
                 fails: np.ndarray) -> tuple[int, int, int]:  # pragma: no cover - compiled
    """Parse the lines of ``buf[i:n]`` into `out` from `row` on, the first being line `line`.

    Returns (the row after the last, undecided tokens, the line after the last), the row -1 when
    the layout is not plain or the lines hold records from `end_row` on. The tokens the kernel
    cannot read exactly go to `fails` as (row, column, start, stop).
    """
    nf = 0
    while i < n:
        if buf[i] == 10:  # an empty line
            i += 1
            line += 1
            continue
        if row >= end_row:
            return -1, nf, line
        for j in range(ncols):
            k = want[j]
            stop = -1
            if k >= 0:
                v, stop = _number(buf, i, n)
                out[k, row] = v
            if stop < 0:
                stop = _skip(buf, i, n)
                if stop < 0:
                    return -1, nf, line
                if k >= 0:
                    if nf >= fails.shape[0]:
                        return -1, nf, line
                    fails[nf, 0], fails[nf, 1], fails[nf, 2], fails[nf, 3] = row, k, i, stop
                    nf += 1
            if j < ncols - 1:
                if stop >= n or buf[stop] != 44:
                    return -1, nf, line
            elif stop < n and buf[stop] == 44:
                return -1, nf, line
            i = stop + 1  # past ',' or '\n' (or the end)
        lines[row] = line
        row += 1
        line += 1
    return row, nf, line


@njit(parallel=True, nogil=True, cache=True)
def _parse_chunks(buf: np.ndarray, bounds: np.ndarray, first: np.ndarray, ncols: int, want: np.ndarray, out: np.ndarray,
                  lines: np.ndarray, fails: np.ndarray, fail_at: np.ndarray, result: np.ndarray) -> None:  # pragma: no cover
    """Parse every chunk ``buf[bounds[c]:bounds[c + 1]]`` in parallel, into rows ``first[c]:first[c + 1]``.

    ``result[c]`` gets (the chunk's rows, -1 when it is not plain; its undecided tokens, which lie
    in ``fails[fail_at[c]:]``; its line ends). Line numbers are the chunk's own, from 0.
    """
    for c in prange(bounds.shape[0] - 1):
        a, b = bounds[c], bounds[c + 1]
        r, nf, ends = _parse_range(buf, a, b, first[c], first[c + 1], 0, ncols, want, out, lines,
                                   fails[fail_at[c]:fail_at[c + 1]])
        result[c, 0] = r - first[c] if r >= 0 else -1
        result[c, 1] = nf
        result[c, 2] = ends  # its line ends (all but the last chunk end with one)


def _bounds(body: bytes, offset: int, n: int, chunks: int | None) -> np.ndarray:
    """(C + 1,) int64: chunk starts in the block, each just after a line end (empty chunks allowed).

    `chunks` chunks, or one a numba thread and none under 256 KiB.
    """
    chunks = max(1, min(int(numba.get_num_threads()), n >> 18) if chunks is None else chunks)
    bounds = [0]
    for c in range(1, chunks):
        at = body.find(b"\n", offset + max(bounds[-1], c * n // chunks))
        bounds.append(n if at < 0 else max(bounds[-1], at + 1 - offset))
    bounds.append(n)
    return np.array(bounds, dtype=np.int64)


def parse_block(body: bytes, ncols: int, columns: list[int], *, offset: int = 0,
                max_rows: int | None = None, chunks: int | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """The wanted columns of a CSV block and each row's line offset, or None (use the exact path).

    Parameters
    ----------
    body : bytes
        Lines of `ncols` comma-separated fields each (``\\n`` ends; empty lines allowed); anything
        but plain ASCII numbers and other fields (quotes, ``#``, other line breaks) gives None.
    ncols : int
        Fields per line.
    columns : list of int
        The field indices to parse, in output order.
    offset : int
        Where the block starts in `body` (no copy is made).
    max_rows : int, optional
        More lines than this: None.
    chunks : int, optional
        Parse the block in this many pieces, split at line ends, in parallel on numba's threads
        (default: one a thread, a single one for a small block). The result does not depend on it.

    Returns
    -------
    values : (len(columns), K) ndarray of float64
        One row per wanted column (each row contiguous).
    lines : (K,) ndarray of int64
        The 0-based line of each row within `body`.

    Examples
    --------
    >>> values, lines = parse_block(b"1, 2.5,x\\n\\n3,-4e-3,y\\n", 3, [1, 0])
    >>> values.tolist(), lines.tolist()
    ([[2.5, -0.004], [1.0, 3.0]], [0, 2])
    >>> parse_block(b"1,nan,x\\n", 3, [1])[0].tolist()
    [[nan]]
    >>> parse_block(b"1,2\\n", 3, [1]) is None
    True
    """
    buf = np.frombuffer(body, dtype=np.uint8, offset=offset)
    bounds = _bounds(body, offset, buf.shape[0], chunks)
    room = np.diff(bounds) // (2 * ncols) + 1  # a record takes at least 2 bytes a field: no count pass needed
    if max_rows is not None:
        room = np.minimum(room, max_rows)
    first = np.zeros(bounds.shape[0], dtype=np.int64)  # each chunk's rows start here
    np.cumsum(room, out=first[1:])
    want = np.full(ncols, -1, dtype=np.int64)
    for k, j in enumerate(columns):
        want[j] = k
    out = np.empty((len(columns), int(first[-1])), dtype=np.float64)  # one contiguous row per column
    lines = np.empty(out.shape[1], dtype=np.int64)
    fail_at = np.zeros(bounds.shape[0], dtype=np.int64)
    np.cumsum(np.maximum(1000, room * len(columns) // 100), out=fail_at[1:])
    fails = np.empty((int(fail_at[-1]), 4), dtype=np.int64)
    result = np.empty((bounds.shape[0] - 1, 3), dtype=np.int64)
    _parse_chunks(buf, bounds, first, ncols, want, out, lines, fails, fail_at, result)
    if (result[:, 0] < 0).any() or (max_rows is not None and result[:, 0].sum() > max_rows) \
            or not _undecided(body, offset, out, fails, fail_at, result[:, 1]):
        return None
    rows = _compact(out, lines, first, result)
    return out[:, :rows], lines[:rows]


@njit(cache=True)
def _compact(out: np.ndarray, lines: np.ndarray, first: np.ndarray, result: np.ndarray) -> int:  # pragma: no cover
    """Move each chunk's rows right after the previous chunk's, in place, and count its lines from the block's start.

    Returns the number of rows. Rows only move down (to smaller indices): a forward copy is safe."""
    row = 0
    line = 0
    for c in range(result.shape[0]):
        src, r = first[c], result[c, 0]
        if src != row:
            for k in range(out.shape[0]):
                for t in range(r):
                    out[k, row + t] = out[k, src + t]
        for t in range(r):
            lines[row + t] = lines[src + t] + line
        row += r
        line += result[c, 2]
    return row


def _undecided(body: bytes, offset: int, out: np.ndarray, fails: np.ndarray, fail_at: np.ndarray,
               counts: np.ndarray) -> bool:
    """Fill in what the kernel left undecided, exactly as ``float()`` reads it; False for a token it refuses."""
    for c, nf in enumerate(counts.tolist()):
        for r, k, start, stop in fails[fail_at[c]:fail_at[c] + nf].tolist():
            try:
                out[k, r] = float(body[offset + start:offset + stop].decode("ascii"))
            except ValueError:
                return False  # not a number: the exact path names the line
    return True
