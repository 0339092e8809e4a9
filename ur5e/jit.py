"""The toolkit's compiled kernels: numba ``@njit`` with an on-disk cache that is writable.

Every kernel module (here and in ``ctc``, which re-exports this one) decorates its hot loops
with :func:`kernel` (``cache=True``, ``nogil=True``, numpy's floating-point error model so a
division by zero gives inf or nan as the plain numpy references do). numba writes its cache
next to the source unless ``NUMBA_CACHE_DIR`` says otherwise; when the packages' directory
is not writable (an installed wheel, a read-only checkout) :func:`configure_cache` points it
at the user's cache directory before numba is first imported. Compilation (or loading from
the cache) happens on a kernel's first call; ``ctc.warmup.warm_up`` makes those calls on
tiny inputs so that it happens before a control loop starts, and says how long it took.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])


def user_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/ctc-toolkit/numba`` (``~/.cache/...`` by default)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ctc-toolkit" / "numba"


def configure_cache() -> None:
    """Point ``NUMBA_CACHE_DIR`` at the user cache when the packages' dir is not writable.

    Leaves an explicit ``NUMBA_CACHE_DIR`` alone. Must run before numba is imported (numba
    reads its configuration once, at import).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    package_dir = Path(__file__).resolve().parents[1]
    if os.access(package_dir, os.W_OK):
        return
    target = user_cache_dir()
    target.mkdir(parents=True, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = str(target)


def kernel(function: F) -> F:
    """``numba.njit(cache=True, nogil=True, error_model="numpy")`` of ``function``."""
    configure_cache()
    import numba

    return cast(F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))


def inline_kernel(function: F) -> F:
    """:func:`kernel` inlined into its callers (small helpers called per element)."""
    configure_cache()
    import numba

    return cast(F, numba.njit(cache=True, nogil=True, error_model="numpy",
                              inline="always")(function))


__all__ = ["configure_cache", "inline_kernel", "kernel", "user_cache_dir"]
