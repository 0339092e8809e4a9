"""Compiled kernels of the robot package: numba ``@njit`` with a writable disk cache.

The same convention as the planning toolkit's kernels (``cache=True``, ``nogil=True``,
numpy's floating-point error model), kept here because the robot package imports nothing
of planning. numba caches next to the source unless ``NUMBA_CACHE_DIR`` is set; when this
package's directory is not writable the cache goes to ``$XDG_CACHE_HOME/ctc-toolkit/numba``
(set before numba is first imported, which reads it once).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])


def _point_cache_at_user_dir() -> None:
    """``NUMBA_CACHE_DIR`` := the user cache when this package is read-only (unless set)."""
    if os.environ.get("NUMBA_CACHE_DIR") or os.access(Path(__file__).resolve().parent,
                                                      os.W_OK):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    target = base / "ctc-toolkit" / "numba"
    target.mkdir(parents=True, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = str(target)


def compiled(function: F) -> F:
    """``numba.njit(cache=True, nogil=True, error_model="numpy")`` of ``function``."""
    _point_cache_at_user_dir()
    import numba

    return cast(F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))
