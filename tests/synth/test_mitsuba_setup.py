"""Dr.Jit's kernel cache goes where we say, not under whatever HOME a process happens to have."""

from __future__ import annotations

from pathlib import Path

from aispo.synth.mitsuba_setup import drjit_cache_dir


def test_cache_dir_precedence(monkeypatch, tmp_path):
    monkeypatch.delenv("DRJIT_CACHE_DIR", raising=False)
    monkeypatch.delenv("AISPO_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert drjit_cache_dir() == tmp_path / "xdg" / "aispo" / "drjit"
    monkeypatch.setenv("AISPO_CACHE_DIR", str(tmp_path / "aispo"))
    assert drjit_cache_dir() == tmp_path / "aispo" / "drjit"
    monkeypatch.setenv("DRJIT_CACHE_DIR", str(tmp_path / "explicit"))
    assert drjit_cache_dir() == Path(tmp_path / "explicit")
