"""The input gates: every file swarmtopo reads passes here before anything is allocated.

One gate per kind of check, used by every reader (logs, domains, maps, output folders,
experiment files): :func:`open_regular` / :func:`read_bytes` (a regular file of bounded size:
FIFOs, devices and folders refused at once, never read past the limit); :func:`load_yaml` (a
safe loader with a depth limit and a budget on the alias-expanded size); :func:`load_json` (a
depth limit); :func:`check_image` (the header's dimensions against the cell budget before
decoding); :func:`read_npz` (every member checked from its ``.npy`` header before it is read:
real numbers only, declared sizes within limits, no duplicate, a plausible compression ratio);
:func:`check_cells` (the one budget on every grid, ``--max-cells``, default :data:`DEFAULT_MAX_CELLS`, set with :func:`cell_budget`).

Messages have the form ``"FILE: expected X, got Y"`` and never quote more than a short prefix of what arrived.

Examples
--------
>>> check_cells((100, 200), what="grid")
20000
>>> with cell_budget(1000):
...     check_cells((100, 200), what="grid")
Traceback (most recent call last):
...
swarmtopo.errors.ParameterError: grid: expected at most 1000 cells (the --max-cells budget), got 100 x 200 = 20000 cells; ...
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import math
import os
import stat
import tokenize
import zipfile
import zlib
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any, BinaryIO

import numpy as np
import yaml

from .errors import ParameterError, SwarmtopoError

__all__ = ["DEFAULT_MAX_CELLS", "MAX_COORDINATE", "MAX_JSON_DEPTH", "MAX_LOG_BYTES", "MAX_RECORDS", "MAX_ROBOT_STEPS",
           "MAX_TEXT_BYTES", "MAX_YAML_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_NODES", "BudgetLoader", "cell_budget", "check_cells",
           "check_image", "current_max_cells", "exists", "load_json", "load_yaml", "open_regular", "read_bytes",
           "read_npz", "read_text"]

#: Default of ``--max-cells``: the most cells any grid (map, image, array) may have.
DEFAULT_MAX_CELLS = 50_000_000
#: Most bytes of a JSON file (``summary.json``, ``topomap.json``, ``evaluation.json``).
MAX_TEXT_BYTES = 64 * 2**20
#: Most bytes of a YAML file (domain, map, experiment; the pure-Python parser reads about 1 MB/s).
MAX_YAML_BYTES = 512 * 2**10
#: Most bytes of a robot log (CSV or NPZ) and of a map image.
MAX_LOG_BYTES = 2**30
#: Most records of a robot log.
MAX_RECORDS = 20_000_000
#: Most robot-steps (robots x duration / dt) of one simulation.
MAX_ROBOT_STEPS = 1_000_000_000
#: Largest coordinate, in metres, of anything in a domain or a log (and of a log's sigma).
MAX_COORDINATE = 1e6
#: Deepest nesting of a YAML document, and most nodes once its aliases are expanded.
MAX_YAML_DEPTH = 64
MAX_YAML_NODES = 200_000
#: Deepest nesting of a JSON document.
MAX_JSON_DEPTH = 64
#: Deflate cannot compress more than about 1032:1; a member claiming more is not what it says.
_MAX_RATIO = 1100

_MAX_CELLS: contextvars.ContextVar[int] = contextvars.ContextVar("swarmtopo_max_cells", default=DEFAULT_MAX_CELLS)


def _count(n: int) -> str:
    """An integer for a message: in full below 10**12, else its order of magnitude (never overflows)."""
    return str(n) if abs(n) < 10**12 else f"about 10^{len(str(abs(n))) - 1}"


def _brief(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


# --------------------------------------------------------------------------- the cell budget


def current_max_cells() -> int:
    """The cell budget in force (``--max-cells``; :data:`DEFAULT_MAX_CELLS` unless set)."""
    return _MAX_CELLS.get()


@contextlib.contextmanager
def cell_budget(max_cells: int | None) -> Iterator[int]:
    """Set the cell budget for the block (None keeps the one in force).

    Raises
    ------
    ParameterError
        When `max_cells` is not a positive integer.
    """
    if max_cells is None:
        yield _MAX_CELLS.get()
        return
    if isinstance(max_cells, bool) or not isinstance(max_cells, int) or max_cells < 1:
        raise ParameterError(f"max_cells: expected a positive integer, got {_brief(max_cells)}")
    token = _MAX_CELLS.set(max_cells)
    try:
        yield max_cells
    finally:
        _MAX_CELLS.reset(token)


def check_cells(shape: Iterable[int], *, what: str, error: type[SwarmtopoError] = ParameterError) -> int:
    """The number of cells of `shape`, or the error when it is over the cell budget."""
    dims = [int(n) for n in shape]
    total = math.prod(dims)
    budget = _MAX_CELLS.get()
    if total > budget:
        size = " x ".join(_count(n) for n in dims)
        count = _count(total)
        raise error(f"{what}: expected at most {budget} cells (the --max-cells budget), got {size} = {count} cells; "
                    f"raise the budget with --max-cells N (or max_cells=N) or choose a coarser resolution")
    return total


# --------------------------------------------------------------------------- regular files


def exists(path: str | os.PathLike[str]) -> bool:
    """``Path(path).exists()``, False also for a name the system refuses (too long, a NUL byte)."""
    try:
        return Path(path).exists()
    except (OSError, ValueError):
        return False


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"


def open_regular(path: str | os.PathLike[str], *, limit: int, what: str,
                 error: type[SwarmtopoError] = ParameterError) -> BinaryIO:
    """Open `path` for reading if it is a regular file of at most `limit` bytes.

    The file is opened without blocking (a FIFO would otherwise wait for a writer forever) and
    checked on the open descriptor, so it cannot be swapped between the check and the read.
    """
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise error(f"{_brief(str(p), 300)}: no such {what}") from None
    except (OSError, ValueError) as err:
        raise error(f"{_brief(str(p), 300)}: cannot read {what}: {getattr(err, 'strerror', None) or err}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{p}: expected a regular file ({what}), got {_kind(st.st_mode)}")
        if st.st_size > limit:
            raise error(f"{p}: expected a {what} of at most {limit} bytes, got {st.st_size} bytes")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | os.PathLike[str], *, limit: int, what: str,
               error: type[SwarmtopoError] = ParameterError) -> bytes:
    """The bytes of a regular file of at most `limit` bytes (never reads more than ``limit + 1``)."""
    with open_regular(path, limit=limit, what=what, error=error) as fh:
        try:
            data = fh.read(limit + 1)
        except OSError as err:
            raise error(f"{path}: cannot read {what}: {err.strerror or err}") from None
    if len(data) > limit:  # the file grew after the check
        raise error(f"{path}: expected a {what} of at most {limit} bytes, got more")
    return data


def read_text(path: str | os.PathLike[str], *, limit: int = MAX_TEXT_BYTES, what: str,
              error: type[SwarmtopoError] = ParameterError, encoding: str = "utf-8") -> str:
    """The text of a regular file (as ``Path.read_text``: universal newlines), bounded by `limit` bytes."""
    data = read_bytes(path, limit=limit, what=what, error=error)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as err:
        raise error(f"{path}: cannot read {what}: expected UTF-8 text, got byte {data[err.start]:#04x} "
                    f"at offset {err.start}") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")


# --------------------------------------------------------------------------- YAML


class _Budget(yaml.YAMLError):
    """A YAML document over the depth or size budget."""

    def __init__(self, problem: str, mark: Any) -> None:
        super().__init__(problem)
        self.problem, self.problem_mark = problem, mark


class BudgetLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with a depth limit and a budget on the alias-expanded size.

    Each composed node's size counts its children with aliases expanded, so a "billion laughs"
    document is refused when its expanded size passes :data:`MAX_YAML_NODES`, long before
    anything is built; nesting deeper than :data:`MAX_YAML_DEPTH` is refused before Python's
    recursion limit is reached.
    """

    max_depth = MAX_YAML_DEPTH
    max_nodes = MAX_YAML_NODES

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0
        self._sizes: dict[int, int] = {}

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > self.max_depth:
                raise _Budget(f"expected at most {self.max_depth} levels of nesting, got more",
                              getattr(self.peek_event(), "start_mark", None))  # type: ignore[no-untyped-call]
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        size = self._size(node)
        if size > self.max_nodes:
            raise _Budget(f"expected at most {self.max_nodes} values with aliases expanded, got {size} "
                          f"(an alias bomb?)", getattr(node, "start_mark", None))
        return node

    def _size(self, node: Any) -> int:
        key = id(node)
        if key in self._sizes:
            return self._sizes[key]
        if isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._sizes.get(id(c), 1) for c in node.value)
        elif isinstance(node, yaml.MappingNode):
            size = 1 + sum(self._sizes.get(id(k), 1) + self._sizes.get(id(v), 1) for k, v in node.value)
        else:
            size = 1
        self._sizes[key] = size
        return size


def load_yaml(text: str, *, path: str | os.PathLike[str], loader: type[BudgetLoader] = BudgetLoader,
              error: type[SwarmtopoError] = ParameterError) -> Any:
    """Parse YAML `text` with `loader` (a :class:`BudgetLoader`); one-line errors naming `path`."""
    try:
        return yaml.load(text, Loader=loader)  # a SafeLoader subclass
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(err, "problem", None) or err).split())
        raise error(f"{path}:{where} malformed YAML: {problem[:200]}") from None
    except RecursionError:
        raise error(f"{path}: malformed YAML: nested too deeply") from None
    except (OverflowError, ValueError) as err:  # PyYAML's own slips: chr() of a \U escape beyond U+10FFFF
        raise error(f"{path}: malformed YAML: {' '.join(str(err).split())[:200]}") from None


# --------------------------------------------------------------------------- JSON


def _depth_ok(value: Any, limit: int) -> bool:
    stack: list[tuple[Any, int]] = [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, (dict, list)):
            if d > limit:
                return False
            stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return True


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def load_json(text: str | bytes, *, path: str | os.PathLike[str], max_depth: int = MAX_JSON_DEPTH,
              allow_nan: bool = True, error: type[SwarmtopoError] = ParameterError) -> Any:
    """Parse JSON with a nesting limit; NaN/Infinity refused unless `allow_nan`; one-line errors."""
    try:
        kwargs: dict[str, Any] = {} if allow_nan else {"parse_constant": _no_constant}
        data = json.loads(text, **kwargs)
    except RecursionError:
        raise error(f"{path}: malformed JSON: expected at most {max_depth} levels of nesting, got more") from None
    except (ValueError, UnicodeDecodeError) as err:
        raise error(f"{path}: malformed JSON: {' '.join(str(err).split())[:200]}") from None
    if not _depth_ok(data, max_depth):
        raise error(f"{path}: malformed JSON: expected at most {max_depth} levels of nesting, got more")
    return data


# --------------------------------------------------------------------------- images


def check_image(fh: IO[bytes], *, where: str, error: type[SwarmtopoError] = ParameterError) -> Any:
    """Open an image from `fh` (header only) and check its size against the cell budget.

    Returns
    -------
    PIL.Image.Image
        Opened lazily: nothing is decoded yet. Close it after use.
    """
    import warnings  # only PIL's bomb warnings are silenced here

    from PIL import Image, UnidentifiedImageError  # PIL is needed for map images only

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            img = Image.open(fh)
    except Image.DecompressionBombError as err:
        raise error(f"{where}: expected at most {current_max_cells()} pixels (the --max-cells budget), got more "
                    f"({' '.join(str(err).split())[:120]})") from None
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError) as err:
        raise error(f"{where} is unreadable: {' '.join(str(err).split())[:200]}") from None
    try:
        width, height = img.size
        check_cells((height, width), what=where, error=error)
    except BaseException:
        img.close()
        raise
    return img


# --------------------------------------------------------------------------- NPZ


def _member_header(zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> tuple[tuple[int, ...], np.dtype[Any], int]:
    """Shape, dtype and header length of an ``.npy`` member, from its header only."""
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version not in ((1, 0), (2, 0), (3, 0)):
            raise ValueError(f"unsupported .npy version {version}")
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        try:  # numpy reads the header's dict with tokenize and literal_eval, which raise their own errors
            shape, _fortran, dtype = read(f)
        except (SyntaxError, tokenize.TokenError, TypeError, RecursionError, MemoryError) as err:
            raise ValueError(f"malformed .npy header of member {info.filename!r} ({type(err).__name__})") from None
        return tuple(int(n) for n in shape), np.dtype(dtype), f.tell()


def _check_member(path: Path, name: str, info: zipfile.ZipInfo, shape: tuple[int, ...], dtype: np.dtype[Any],
                  header: int, *, kinds: Mapping[str, str], max_elements: int,
                  error: type[SwarmtopoError]) -> None:
    allowed = kinds.get(name, kinds.get("*", "fiub"))
    if dtype.hasobject or dtype.kind not in allowed or dtype.fields is not None or dtype.subdtype is not None:
        want = {"f": "float", "i": "integer", "u": "unsigned integer", "b": "bool", "U": "string"}
        raise error(f"{path}: member {name!r}: expected {' or '.join(want[k] for k in allowed)} values, "
                    f"got dtype {_brief(str(dtype), 40)}")
    if dtype.kind == "f" and dtype.itemsize not in (4, 8):
        raise error(f"{path}: member {name!r}: expected float32 or float64 values, got dtype {dtype}")
    count = math.prod(shape)
    if count > max_elements:
        raise error(f"{path}: member {name!r}: expected at most {max_elements} values, got shape {_brief(shape, 60)} "
                    f"= {_count(count)} values")
    if count * dtype.itemsize > 8 * max_elements:
        raise error(f"{path}: member {name!r}: expected at most {8 * max_elements} bytes of data, got "
                    f"{count * dtype.itemsize}")
    if info.file_size != header + count * dtype.itemsize:
        raise error(f"{path}: member {name!r}: expected {header + count * dtype.itemsize} bytes for shape "
                    f"{_brief(shape, 60)} of {dtype}, got {info.file_size} (truncated or padded)")


def _members(zf: zipfile.ZipFile, path: Path, error: type[SwarmtopoError]) -> list[zipfile.ZipInfo]:
    infos = zf.infolist()
    names = [i.filename for i in infos]
    if len(set(names)) != len(names):
        seen: set[str] = set()
        dup = next(n for n in names if n in seen or seen.add(n))  # type: ignore[func-returns-value]
        raise error(f"{path}: expected distinct members, got {dup!r} twice")
    for info in infos:
        if not info.filename.endswith(".npy"):
            raise error(f"{path}: expected only .npy members, got {_brief(info.filename, 60)}")
        if info.flag_bits & 0x1:
            raise error(f"{path}: member {_brief(info.filename, 60)}: expected plain data, got an encrypted member")
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise error(f"{path}: member {info.filename!r}: expected stored or deflated data, got compression "
                        f"method {info.compress_type}")
        if info.file_size > 2**20 and info.file_size > _MAX_RATIO * max(info.compress_size, 1):
            raise error(f"{path}: member {info.filename!r}: expected a compression ratio below {_MAX_RATIO}:1, "
                        f"got {info.file_size} bytes from {info.compress_size}")
    return infos


def read_npz(path: str | os.PathLike[str], *, what: str, kinds: Mapping[str, str] | None = None,
             max_elements: int | None = None, limit: int = MAX_LOG_BYTES, shape: tuple[int, ...] | None = None,
             shape_note: str = "", error: type[SwarmtopoError] = ParameterError) -> dict[str, np.ndarray]:
    """Every member of an NPZ archive, each checked from its header before it is read.

    Parameters
    ----------
    path : str or Path
    what : str
        The kind of file, for messages (``"robot log"``, ``"maps file"``).
    kinds : mapping of str to str, optional
        Allowed dtype kinds per member name (numpy kind letters, e.g. ``"f"`` for float,
        ``"iu"`` for integers, ``"b"`` for bool, ``"U"`` for a string); ``"*"`` for the others.
        Default: real numbers and bools (``"fiub"``) for every member; complex and object
        arrays are always refused.
    max_elements : int, optional
        Most values per member; default the cell budget.
    limit : int
        Most bytes of the file.
    shape : tuple of int, optional
        The shape every member must have (checked from its header); `shape_note` ends the message.

    Returns
    -------
    dict of str to ndarray
        Member name (without ``.npy``) to array.
    """
    p = Path(path)
    kinds = {} if kinds is None else kinds
    most = current_max_cells() if max_elements is None else max_elements
    want = None if shape is None else tuple(shape)
    try:
        with open_regular(p, limit=limit, what=what, error=error) as fh, zipfile.ZipFile(fh) as zf:
            out: dict[str, np.ndarray] = {}
            for info in _members(zf, p, error):
                name = info.filename[:-4]
                got, dtype, header = _member_header(zf, info)
                if want is not None and got != want:
                    raise error(f"{p}: array {name!r} has shape {_brief(got, 60)}, expected {want}{shape_note}")
                _check_member(p, name, info, got, dtype, header, kinds=kinds, max_elements=most, error=error)
                with zf.open(info) as f:
                    out[name] = np.lib.format.read_array(f, allow_pickle=False)
                    if f.read(1):  # also reaches the end of the stream, where the CRC-32 is checked
                        raise ValueError(f"member {info.filename!r} has trailing data")
            return out
    except SwarmtopoError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, NotImplementedError, KeyError, RuntimeError,
            zlib.error) as err:
        raise error(f"{p}: cannot read {what}: not a readable NPZ archive: {' '.join(str(err).split())[:200]}") from None
