"""The toolkit's compiled kernels: :mod:`ur5e.jit`'s numba decorator and cache convention,
shared by every kernel module of ``ctc`` (``ctc`` may use ``ur5e``; one convention)."""

from __future__ import annotations

from ur5e.jit import configure_cache, inline_kernel, kernel, user_cache_dir

__all__ = ["configure_cache", "inline_kernel", "kernel", "user_cache_dir"]
