"""Small I/O helpers shared by every writer: atomic writes of files and of whole folders."""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from .errors import ParameterError

__all__ = ["atomic_folder", "atomic_write", "atomic_path", "json_default", "recover_folder"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success it is renamed onto `path`.

    On any exception the temporary file is removed and `path` is left untouched, so nothing
    already written is lost or half-overwritten.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        # mkstemp creates the file with mode 0600; give the result the mode a plain open()
        # would (the existing file's mode, else 0666 less the umask).
        os.chmod(tmp_path, _target_mode(target))
        yield tmp_path
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def _target_mode(target: Path) -> int:
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[Any]], None], *, binary: bool = False) -> Path:
    """Call ``write(fileobj)`` on a temporary file beside `path`, then rename it onto `path`."""
    with atomic_path(path) as tmp, open(tmp, "wb" if binary else "w", newline=None if binary else "") as fh:
        write(fh)
    return Path(path)


def json_default(obj: Any) -> Any:
    """``json.dump(default=...)`` for numpy scalars and arrays and paths."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


# --------------------------------------------------------------------------- whole folders

_STAGING = ".swarmtopo-new-"
_ASIDE = ".swarmtopo-old-"
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: this file system or kernel cannot exchange
        return False
    raise OSError(err, os.strerror(err), str(a), None, str(b))


def _leftovers(target: Path) -> list[Path]:
    pattern = re.compile(rf"^\.{re.escape(target.name)}({re.escape(_STAGING)}|{re.escape(_ASIDE)})")
    try:
        return sorted(p for p in target.parent.iterdir() if pattern.match(p.name))
    except FileNotFoundError:
        return []


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def recover_folder(target: str | os.PathLike[str], *, complete: str) -> None:
    """Finish or undo a folder swap that a killed process left half done, and remove its leftovers.

    When `target` is missing, a staged folder holding `complete` (the file written last) is
    renamed into place, else the folder set aside; every other leftover is removed.
    """
    target = Path(target)
    left = _leftovers(target)
    if not target.exists():
        staged = [p for p in left if _STAGING in p.name and (p / complete).is_file()]
        aside = [p for p in left if _ASIDE in p.name]
        for candidate in staged + aside:
            os.rename(candidate, target)
            left.remove(candidate)
            break
    for path in left:
        _remove(path)


def _check_replaceable(target: Path, allowed: Iterable[str]) -> None:
    if not target.exists():
        return
    if not target.is_dir():
        raise ParameterError(f"{target}: expected a folder for the outputs, got a file")
    names = set(allowed)
    foreign = sorted(p.name for p in target.iterdir()
                     if p.name not in names and not (p.name.startswith(".") and p.name.endswith(".tmp")))
    if foreign:
        raise ParameterError(f"{target}: expected an empty folder or an earlier output folder (a build replaces it "
                             f"whole), got other files: {', '.join(map(repr, foreign[:3]))}"
                             f"{' ...' if len(foreign) > 3 else ''}; choose another output folder")


@contextlib.contextmanager
def atomic_folder(target: str | os.PathLike[str], *, allowed: Iterable[str], complete: str) -> Iterator[Path]:
    """Yield an empty staging folder beside `target`; on success it replaces `target` whole.

    The staging folder is a hidden sibling, so the swap is a rename on one file system. Where the
    kernel can (Linux ``renameat2``), the old and new folders are exchanged in one step: a process
    killed at any moment leaves either the old folder or the new one, complete. Elsewhere the old
    folder is renamed aside first, and :func:`recover_folder` (run here before anything else)
    completes the swap after a kill. On an exception the staging folder is removed and `target`
    is left untouched.

    Parameters
    ----------
    target : str or Path
        The folder to replace (created when missing).
    allowed : iterable of str
        The names an existing `target` may hold (an earlier build's outputs); anything else is
        refused, so that a build never deletes files it did not write.
    complete : str
        The file written last into the staging folder (its presence marks it complete).

    Raises
    ------
    ParameterError
        When `target` is a file, or a folder holding other files than `allowed`.
    """
    target = Path(os.path.realpath(target))
    target.parent.mkdir(parents=True, exist_ok=True)
    recover_folder(target, complete=complete)
    _check_replaceable(target, allowed)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}{_STAGING}", dir=target.parent))
    try:
        os.chmod(staging, 0o777 & ~_umask())
        yield staging
        _swap(staging, target)
    except BaseException:
        _remove(staging)
        raise


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _swap(staging: Path, target: Path) -> None:
    """Put `staging` in the place of `target` (see :func:`atomic_folder`) and remove the old folder."""
    if not target.exists():
        os.rename(staging, target)
        return
    if _exchange(staging, target):
        _remove(staging)  # now the old folder
        return
    aside = Path(tempfile.mkdtemp(prefix=f".{target.name}{_ASIDE}", dir=target.parent))
    os.rmdir(aside)
    os.rename(target, aside)
    os.rename(staging, target)
    _remove(aside)
