"""The compiled kernels' cache directory and warm-up."""

from __future__ import annotations

from pathlib import Path

import pytest

from ctc.core import jit


def test_warm_up_reports_every_kernel_module() -> None:
    """warm_up compiles (or loads) every kernel module and times each."""
    times = jit.warm_up()
    assert set(times) == set(jit.KERNEL_MODULES)
    assert all(t >= 0.0 for t in times.values())


def test_cache_dir_moves_to_user_cache_when_package_is_read_only(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Without a writable package dir NUMBA_CACHE_DIR points into XDG_CACHE_HOME."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(jit.os, "access", lambda path, mode: False)
    jit.configure_cache()
    assert jit.os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "ctc-toolkit" / "numba")
    assert (tmp_path / "ctc-toolkit" / "numba").is_dir()


def test_explicit_cache_dir_is_kept(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """An explicit NUMBA_CACHE_DIR is left alone."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setattr(jit.os, "access", lambda path, mode: False)
    jit.configure_cache()
    assert jit.os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")
