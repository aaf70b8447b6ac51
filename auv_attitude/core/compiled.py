# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The numba decorators of the package: compiled on first use, cached on all of the core's sources.

Two things set them apart from ``numba.njit``:

- **Keyed on the core.**  numba's cache checks only the source file of the function it caches:
  a compiled step that calls an estimator's ``update`` in another module would keep running the
  old ``update`` after that module changed (a ``git pull`` that touches a method but not the
  kernel).  These cache through locators whose source stamp is a digest of every ``.py`` file
  of ``auv_attitude/core`` (content, not times), so any change of the core's code compiles
  again and nothing stale is ever loaded.  They are numba's own locators (the in-tree
  ``__pycache__`` next to the source, else ``NUMBA_CACHE_DIR``, else the user-wide cache),
  registered first for the package's files only.
- **numba only when something runs compiled.**  Decorating makes a :class:`Compiled` that
  holds the Python function; numba is imported, and every :class:`Compiled` of the loaded
  modules turned into its numba dispatcher, at the first call of one of them (or
  :func:`materialize`).  A process that runs only ahead-of-time compiled code
  (:mod:`auv_attitude.core.estimation.aot`: the estimator node) never imports numba, which
  saves most of its start-up.

Every compiled function of the package uses these decorators (``test_layers`` checks that no
other module calls ``numba.njit``).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path
import sys
import threading

CORE = Path(__file__).resolve().parent
_PACKAGE = __name__.split('.')[0]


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


class Compiled:
    """A function to be compiled by numba with ``options`` when first used."""

    _all: list['Compiled'] = []

    def __init__(self, py_func, options: dict):
        self.py_func = py_func
        self.options = options
        self.dispatcher = None
        functools.update_wrapper(self, py_func)
        Compiled._all.append(self)

    def __call__(self, *args):
        """Run the compiled function (compiling, or loading from the cache, the first time)."""
        if self.dispatcher is None:
            materialize()
        return self.dispatcher(*args)


_LOCK = threading.Lock()


def materialize() -> None:
    """
    Import numba and turn every :class:`Compiled` into its numba dispatcher, in place.

    The module globals that hold one (``from ... import f`` copies the binding) get the
    dispatcher, so that compiled callers see compiled callees, as plain ``numba.njit`` would.
    """
    with _LOCK:
        pending = [c for c in Compiled._all if c.dispatcher is None]
        if not pending:
            return
        import numba
        _register_locators()
        for c in pending:
            c.dispatcher = numba.njit(**c.options)(c.py_func)
        for name, module in list(sys.modules.items()):
            if not (name == _PACKAGE or name.startswith(_PACKAGE + '.')) or module is None:
                continue
            for attr, value in list(vars(module).items()):
                if isinstance(value, Compiled):
                    setattr(module, attr, value.dispatcher)


def _register_locators() -> None:
    from numba.core import caching

    def ours(py_file: str) -> bool:
        try:
            return Path(py_file).resolve().is_relative_to(CORE)
        except OSError:
            return False

    def core_keyed(base: type) -> type:
        class CoreKeyed(base):
            def get_source_stamp(self):
                return core_digest()

            @classmethod
            def from_function(cls, py_func, py_file):
                return super().from_function(py_func, py_file) if ours(py_file) else None

        CoreKeyed.__name__ = CoreKeyed.__qualname__ = 'CoreKeyed' + base.__name__
        return CoreKeyed

    classes = caching.CacheImpl._locator_classes
    if not any(getattr(c, '__name__', '').startswith('CoreKeyed') for c in classes):
        classes[:0] = [core_keyed(c) for c in (caching.UserProvidedCacheLocator,
                                               caching.InTreeCacheLocator,
                                               caching.UserWideCacheLocator)]


def _decorator(**options):
    def wrap(py_func):
        return Compiled(py_func, options)
    return wrap


#: A compiled function of one run and one sample: cached, no GIL.
jit = _decorator(cache=True, nogil=True)
#: The same, inlined into its caller at numba's IR level.
inline = _decorator(cache=True, nogil=True, inline='always')
#: A compiled loop whose ``numba.prange`` runs on numba's threads.
parallel = _decorator(cache=True, nogil=True, parallel=True)
#: :data:`jit` with numpy's error model: a division by zero gives inf or NaN, which the caller
#: checks, instead of raising (and the division needs no zero test).  No ``fastmath``: the
#: numbers must not depend on the CPU the code was compiled for (the ahead-of-time module is
#: built for any x86-64, numba for this one; test_aot checks they agree to the bit).
jit_np = _decorator(cache=True, nogil=True, error_model='numpy')
#: :data:`jit_np`, inlined into its caller.
inline_np = _decorator(cache=True, nogil=True, error_model='numpy', inline='always')
