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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["parse_block"]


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


@njit(cache=True)
def _mul64(a: np.uint64, b: np.uint64) -> tuple[np.uint64, np.uint64]:  # pragma: no cover - compiled
    mask = np.uint64(0xFFFFFFFF)
    s32 = np.uint64(32)
    a_lo, a_hi = a & mask, a >> s32
    b_lo, b_hi = b & mask, b >> s32
    p0 = a_lo * b_lo
    p1 = a_lo * b_hi
    p2 = a_hi * b_lo
    p3 = a_hi * b_hi
    mid = (p0 >> s32) + (p1 & mask) + (p2 & mask)
    hi = p3 + (p1 >> s32) + (p2 >> s32) + (mid >> s32)
    lo = (mid << s32) | (p0 & mask)
    return hi, lo


@njit(cache=True)
def _clz(x: np.uint64) -> int:  # pragma: no cover - compiled
    """Leading zero bits of a non-zero uint64 (binary search)."""
    n = 0
    if x <= np.uint64(0x00000000FFFFFFFF):
        n += 32
        x = x << np.uint64(32)
    if x <= np.uint64(0x0000FFFFFFFFFFFF):
        n += 16
        x = x << np.uint64(16)
    if x <= np.uint64(0x00FFFFFFFFFFFFFF):
        n += 8
        x = x << np.uint64(8)
    if x <= np.uint64(0x0FFFFFFFFFFFFFFF):
        n += 4
        x = x << np.uint64(4)
    if x <= np.uint64(0x3FFFFFFFFFFFFFFF):
        n += 2
        x = x << np.uint64(2)
    if x <= np.uint64(0x7FFFFFFFFFFFFFFF):
        n += 1
    return n


@njit(cache=True)
def _eisel_lemire(man: np.uint64, exp10: int, neg: bool, table: np.ndarray) -> tuple[float, bool]:  # pragma: no cover
    """Go's ``eiselLemire64``: the double nearest ``man * 10**exp10``, or ok=False when unsure."""
    one = np.uint64(1)
    if exp10 < _MIN_EXP10 or exp10 > _MIN_EXP10 + table.shape[0] - 1:
        return 0.0, False
    clz = _clz(man)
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
    v = math.ldexp(float(ret_mantissa), int(ret_exp2) - 1075)  # 53 bits with the leading one: exact
    return (-v if neg else v), True


@njit(cache=True)
def _number(buf: np.ndarray, i: int, n: int, table: np.ndarray, exact: np.ndarray) -> tuple[float, int]:  # pragma: no cover
    """The number of the field starting at `i`: (value, position of the ',' or line end after it).

    Spaces and tabs around it are skipped. The position is -1 when the field is not a plain
    number or its value cannot be decided here for certain.
    """
    while i < n and (buf[i] == 32 or buf[i] == 9):
        i += 1
    neg = False
    if i < n and (buf[i] == 45 or buf[i] == 43):  # '-' '+'
        neg = buf[i] == 45
        i += 1
    man = np.uint64(0)
    digits = 0
    seen = 0
    exp10 = 0
    last = 0
    while i < n and 48 <= buf[i] <= 57:
        last = buf[i] - 48
        seen += 1
        if digits > 0 or last != 0:
            if digits >= 19:
                return 0.0, -1
            man = man * np.uint64(10) + np.uint64(last)
            digits += 1
        i += 1
    if i < n and buf[i] == 46:  # '.'
        i += 1
        while i < n and 48 <= buf[i] <= 57:
            last = buf[i] - 48
            seen += 1
            if digits > 0 or last != 0:
                if digits >= 19:
                    return 0.0, -1
                man = man * np.uint64(10) + np.uint64(last)
                digits += 1
            exp10 -= 1
            i += 1
    if seen == 0:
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
    two53 = np.uint64(9007199254740992)
    if last == 0 and (man > two53 or exp10 < -22 or exp10 > 22):
        while man % np.uint64(10) == np.uint64(0):  # 12.50 is 125e-1: Clinger's path more often
            man = man // np.uint64(10)
            exp10 += 1
    if man <= two53 and -22 <= exp10 <= 22:  # Clinger: both exact, one rounding
        v = float(man)
        v = v * exact[exp10] if exp10 >= 0 else v / exact[-exp10]
        return (-v if neg else v), i
    v, ok = _eisel_lemire(man, exp10, neg, table)
    return v, (i if ok else -1)


@njit(cache=True)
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


@njit(cache=True)
def _parse(buf: np.ndarray, ncols: int, want: np.ndarray, out: np.ndarray, lines: np.ndarray,
           table: np.ndarray, exact: np.ndarray, fails: np.ndarray) -> tuple[int, int]:  # pragma: no cover
    """Parse every line of `buf` into `out`: (rows, undecided tokens), rows -1 when the layout is not plain.

    The tokens the kernel cannot read exactly go to `fails` as (row, column, start, stop).
    """
    n = buf.shape[0]
    i = 0
    row = 0
    line = 0
    nf = 0
    while i < n:
        if buf[i] == 10:  # an empty line
            i += 1
            line += 1
            continue
        if row >= out.shape[1]:
            return -1, nf
        for j in range(ncols):
            k = want[j]
            stop = -1
            if k >= 0:
                v, stop = _number(buf, i, n, table, exact)
                out[k, row] = v
            if stop < 0:
                stop = _skip(buf, i, n)
                if stop < 0:
                    return -1, nf
                if k >= 0:
                    if nf >= fails.shape[0]:
                        return -1, nf
                    fails[nf, 0], fails[nf, 1], fails[nf, 2], fails[nf, 3] = row, k, i, stop
                    nf += 1
            if j < ncols - 1:
                if stop >= n or buf[stop] != 44:
                    return -1, nf
            elif stop < n and buf[stop] == 44:
                return -1, nf
            i = stop + 1  # past ',' or '\n' (or the end)
        lines[row] = line
        row += 1
        line += 1
    return row, nf


def parse_block(body: bytes, ncols: int, columns: list[int], *, offset: int = 0,
                max_rows: int | None = None) -> tuple[np.ndarray, np.ndarray] | None:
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
    rows = buf.shape[0] // (2 * ncols) + 1  # a record takes at least 2 bytes a field: no count pass needed
    if max_rows is not None:
        rows = min(rows, max_rows)
    want = np.full(ncols, -1, dtype=np.int64)
    for k, j in enumerate(columns):
        want[j] = k
    out = np.empty((len(columns), rows), dtype=np.float64)  # one contiguous row per column
    lines = np.empty(rows, dtype=np.int64)
    fails = np.empty((max(1000, rows * len(columns) // 100), 4), dtype=np.int64)
    k, nf = _parse(buf, ncols, want, out, lines, _POW10, _EXACT, fails)
    if k < 0:
        return None
    for r, c, start, stop in fails[:nf].tolist():  # what the kernel left undecided: exactly as float() reads it
        try:
            out[c, r] = float(body[offset + start:offset + stop].decode("ascii"))
        except ValueError:
            return None  # not a number: the exact path names the line
    return out[:, :k], lines[:k]
