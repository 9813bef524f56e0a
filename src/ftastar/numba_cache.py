"""numba's on-disk cache keyed on every source file a package's compiled kernels inline.

numba invalidates a cached function only when *its own* source file changes.  A
kernel that inlines (calls) compiled functions of other files would silently
stay stale on disk after an edit there.  :func:`key_cache_on_sources` registers
a package directory with the list of its kernel files; every ``cache=True``
function defined in a file of that directory is then stamped with one hash of
all of those files, so an edit to any of them recompiles them all.

Call it at import time, *before* the ``@njit(cache=True)`` decorators of the
directory run (numba picks the cache locator when a function is decorated),
e.g. at the top of the first kernel module the package imports::

    from ..numba_cache import key_cache_on_sources
    key_cache_on_sources(__file__, ("model.py", "guidance.py", "simulate.py"))

If numba's internals differ from what this module expects, nothing is
installed and numba's default behaviour (per-file stamps) applies.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Iterable
from typing import Any

#: Registered directories -> the kernel source files (absolute paths) their stamp covers.
_PACKAGES: dict[str, tuple[str, ...]] = {}


@functools.cache
def _content_hash(stats: tuple[tuple[str, int, int], ...]) -> bytes:
    """SHA-256 of the files named in ``stats`` (re-read only when a size or mtime changes)."""
    h = hashlib.sha256()
    for path, _, _ in stats:
        try:
            with open(path, "rb") as fh:
                h.update(fh.read())
        except OSError:
            h.update(b"missing:" + path.encode())
    return h.digest()


def sources_stamp(directory: str) -> bytes:
    """The stamp of a registered ``directory``: a hash of the contents of all its kernel files."""
    stats = []
    for path in _PACKAGES[directory]:
        try:
            st = os.stat(path)
            stats.append((path, st.st_mtime_ns, st.st_size))
        except OSError:
            stats.append((path, 0, 0))
    return _content_hash(tuple(stats))


def _registered_dir(py_file: str) -> str | None:
    d = os.path.dirname(os.path.abspath(py_file))
    return d if d in _PACKAGES else None


def _locator_bases() -> tuple[list[Any], list[type]] | None:
    """numba's list of cache-locator classes and the bases to derive from (None if unknown)."""
    try:
        from numba.core import caching

        impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
        if impl is None:
            return None
        classes = impl._locator_classes
        bases = [b for b in (getattr(caching, "UserProvidedCacheLocator", None)
                             or getattr(caching, "_UserProvidedCacheLocator", None),
                             getattr(caching, "InTreeCacheLocator", None)
                             or getattr(caching, "_InTreeCacheLocator", None)) if b is not None]
    except Exception:  # pragma: no cover - other numba versions
        return None
    return classes, bases


def _make_locator(base: type) -> type:
    class _Locator(base):
        _ftastar_sources = True

        def get_source_stamp(self):
            return sources_stamp(self._ftastar_dir)

        @classmethod
        def from_function(cls, py_func, py_file):
            d = _registered_dir(py_file)
            if d is None:
                return None
            loc = super().from_function(py_func, py_file)
            if loc is not None:
                loc._ftastar_dir = d
            return loc

    _Locator.__name__ = "FtastarSources" + base.__name__.lstrip("_")
    return _Locator


def key_cache_on_sources(module_file: str, sources: Iterable[str]) -> bool:
    """Key the numba cache of every kernel in ``module_file``'s directory on all of ``sources``.

    Parameters
    ----------
    module_file : str
        ``__file__`` of any module of the package (its directory is registered).
    sources : iterable of str
        File names, relative to that directory, of every module whose compiled
        functions the package's kernels inline.

    Returns
    -------
    bool
        True if the locators are installed (now or before), False if numba's
        internals are not the expected ones (then numba's default applies).
    """
    directory = os.path.dirname(os.path.abspath(module_file))
    _PACKAGES[directory] = tuple(os.path.join(directory, s) for s in sources)
    found = _locator_bases()
    if found is None:
        return False
    classes, bases = found
    if any(getattr(c, "_ftastar_sources", False) for c in classes):
        return True
    classes[0:0] = [_make_locator(b) for b in bases]
    return True
