"""numba's on-disk cache outside the installed package (private; imported only where numba is used).

numba's ``cache=True`` writes next to the module by default, inside the
installed package.  :func:`jit` caches in :func:`cache_dir` instead:
``NUMBA_CACHE_DIR`` when set, else the user's cache directory
(``$XDG_CACHE_HOME/granfabric/numba``, by default
``~/.cache/granfabric/numba``); where neither can be written the function
is compiled in each process and not cached.  Used by the compiled dump
parser (``adapters/_numparse.py``) and the solver's kernels
(``granfabric/nscd/_kernels.py``).
"""

from __future__ import annotations

import os
import tempfile
from typing import Any

import numba

#: numba's configuration module (its attributes are set at run time, which type checkers cannot see)
_config: Any = numba.config

__all__ = ["cache_dir", "jit"]


def _writable(path: str) -> bool:
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def cache_dir() -> str | None:
    """Where the compiled parser is cached: ``NUMBA_CACHE_DIR``, else the user's cache directory.

    The user's directory is ``$XDG_CACHE_HOME/granfabric/numba``
    (``~/.cache/granfabric/numba`` without ``XDG_CACHE_HOME``).  None when
    the directory cannot be created or written: the parser is then not
    cached.  Never the package's own directory.
    """
    if _config.CACHE_DIR:
        return _config.CACHE_DIR if _writable(_config.CACHE_DIR) else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = os.path.join(base, "granfabric", "numba")
    return path if os.path.isabs(path) and _writable(path) else None


def jit(**kw):
    """numba.njit; with ``cache=True``, cached in :func:`cache_dir` (not cached when it is None).

    numba picks a cache's directory when a function is decorated, from
    ``numba.config.CACHE_DIR`` (what ``NUMBA_CACHE_DIR`` sets): it is set
    to the directory for this decoration only and restored afterwards.
    """
    if not kw.pop("cache", False):
        return numba.njit(**kw)
    where = cache_dir()
    if where is None:
        return numba.njit(**kw)

    def decorate(fn):
        saved = _config.CACHE_DIR
        _config.CACHE_DIR = where
        try:
            return numba.njit(cache=True, **kw)(fn)
        except RuntimeError:  # pragma: no cover - numba found no usable locator
            return numba.njit(**kw)(fn)
        finally:
            _config.CACHE_DIR = saved

    return decorate
