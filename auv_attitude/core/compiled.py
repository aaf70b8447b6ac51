# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The numba decorators of the package, whose on-disk cache is keyed on all of the core's sources.

numba's cache checks only the source file of the function it caches: a compiled step that calls
an estimator's ``update`` in another module would keep running the old ``update`` after that
module changed (a ``git pull`` that touches a method but not the kernel).  :func:`jit` and its
variants cache through locators whose source stamp is a digest of every ``.py`` file of
``auv_attitude/core`` (content, not times), so any change of the core's code compiles again
and nothing stale is ever loaded.  They are the same locators as numba's own (the in-tree
``__pycache__`` next to the source, else ``NUMBA_CACHE_DIR``, else the user-wide cache),
registered first for the package's files only.

Every compiled function of the package uses these decorators (``test_layers`` checks that no
module calls ``numba.njit`` itself).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numba
from numba.core import caching

CORE = Path(__file__).resolve().parent


@functools.lru_cache(maxsize=None)
def _file_digest(path: str, mtime_ns: int, size: int) -> bytes:
    """Return the sha256 of a file's bytes (memoised on its stat, as numba's own)."""
    with open(path, 'rb') as fh:
        return hashlib.sha256(fh.read()).digest()


@functools.lru_cache(maxsize=None)
def core_digest() -> str:
    """Return the digest of every ``.py`` file of ``auv_attitude/core`` (names, contents; once)."""
    h = hashlib.sha256()
    for path in sorted(CORE.rglob('*.py')):
        st = os.stat(path)
        h.update(str(path.relative_to(CORE)).encode() + b'\0')
        h.update(_file_digest(str(path), st.st_mtime_ns, st.st_size))
    return h.hexdigest()


def _ours(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(CORE)
    except OSError:
        return False


def _core_keyed(base: type) -> type:
    """Return a subclass of a numba locator that applies to the core's files, keyed on all."""

    class CoreKeyed(base):
        def get_source_stamp(self):
            return core_digest()

        @classmethod
        def from_function(cls, py_func, py_file):
            return super().from_function(py_func, py_file) if _ours(py_file) else None

    CoreKeyed.__name__ = CoreKeyed.__qualname__ = 'CoreKeyed' + base.__name__
    return CoreKeyed


def _register() -> None:
    classes = caching.CacheImpl._locator_classes
    if any(getattr(c, '__name__', '').startswith('CoreKeyed') for c in classes):
        return
    ours = [_core_keyed(c) for c in (caching.UserProvidedCacheLocator,
                                     caching.InTreeCacheLocator,
                                     caching.UserWideCacheLocator)]
    classes[:0] = ours


_register()

#: A compiled function of one run and one sample: cached, no GIL.
jit = numba.njit(cache=True, nogil=True)
#: The same, inlined into its caller at numba's IR level.
inline = numba.njit(cache=True, nogil=True, inline='always')
#: A compiled loop whose ``numba.prange`` runs on numba's threads.
parallel = numba.njit(cache=True, nogil=True, parallel=True)
