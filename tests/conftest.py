"""Shared fixtures: a private LCM port per test, and processes that are always cleaned up."""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

import pytest

from tests.support import Processes, free_udpm_url


@pytest.fixture(autouse=True)
def lcm_url(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> str:
    """Every test talks on its own udpm port, so parallel runs never hear each other."""
    url = free_udpm_url()
    monkeypatch.setenv("LCM_DEFAULT_URL", url)
    monkeypatch.setenv("ROSCO_HOME", str(tmp_path / "rosco_home"))
    return url


@pytest.fixture
def processes() -> Iterator[Processes]:
    procs = Processes()
    try:
        yield procs
    finally:
        procs.stop_all()
