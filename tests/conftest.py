"""Shared fixtures: a private LCM port per test, and processes that are always cleaned up."""
from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Iterator

import pytest

from tests.support import Processes


def _free_udpm_url() -> str:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    index = int(worker[2:]) if worker[2:].isdigit() else 0
    port = 20000 + index * 10000 + random.randrange(10000)
    return f"udpm://239.255.76.67:{port}?ttl=0"


@pytest.fixture(autouse=True)
def lcm_url(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> str:
    """Every test talks on its own udpm port, so parallel runs never hear each other."""
    url = _free_udpm_url()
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
