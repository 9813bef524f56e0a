"""Writing output files safely: checked destinations and atomic replacement.

Every file ftastar writes goes through :func:`atomic_path` (or the helpers built on
it): the data is written to a temporary name beside the destination and renamed
over it only when complete, so an interrupted or failing run never leaves a
half-written file.  Unwritable destinations raise :class:`~ftastar.errors.InputError`
naming the option, before any work is done where the caller checks early.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import InputError


def check_output_file(path: str | os.PathLike, option: str) -> Path:
    """Raise InputError unless ``path`` can be created or replaced as a regular file.

    Parameters
    ----------
    path : path-like
        Destination file.
    option : str
        The option or field that named it (``"--html"``), for the message.
    """
    p = Path(path)
    if p.exists() and not p.is_file():
        raise InputError(option, f"{str(p)!r} exists and is not a regular file (a directory or device); give a file path")
    parent = p.parent if str(p.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise InputError(option, f"{str(parent)!r} is not a directory")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(option, f"cannot write under {str(probe)!r} (permission denied)")
    return p


def check_output_dir(path: str | os.PathLike, option: str) -> Path:
    """Raise InputError unless ``path`` is (or can be created as) a writable directory."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(option, f"{str(p)!r} exists and is not a directory; give a directory path")
    probe = p
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(option, f"{str(probe)!r} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(option, f"cannot write under {str(probe)!r} (permission denied)")
    return p


def make_output_dir(path: str | os.PathLike, option: str) -> Path:
    """:func:`check_output_dir`, then create it (with parents)."""
    p = check_output_dir(path, option)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(option, f"cannot create directory {str(p)!r}: {err.strerror or err}") from None
    return p


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, option: str = "output") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` if the block succeeds.

    The temporary file keeps ``path``'s suffix (matplotlib and pandas choose the
    format from it).  On any exception the temporary file is removed and ``path``
    is left as it was.  An ``OSError`` while writing (disk full, permission) becomes
    an InputError naming ``option``.
    """
    p = check_output_file(path, option)
    parent = p.parent if str(p.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".part{p.suffix}", dir=parent)
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; the result gets the usual mode
        os.close(fd)
    except OSError as err:
        raise InputError(option, f"cannot write {str(p)!r}: {err.strerror or err}") from None
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, p)
    except OSError as err:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise InputError(option, f"cannot write {str(p)!r}: {err.strerror or err}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def write_text(path: str | os.PathLike, text: str, option: str = "output") -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8); returns the path."""
    with atomic_path(path, option) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes, option: str = "output") -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_path(path, option) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)
