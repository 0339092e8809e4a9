"""The compiled kernels' cache directory."""

from __future__ import annotations

from pathlib import Path

import pytest

from ur5e import jit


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
