"""The shipped behaviors: all valid; the ones already tuned run to `succeeded` in the default home."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from executive.behavior import load_behavior

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted((REPO / "behaviors").rglob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_shipped_behavior_validates(path: Path):
    assert load_behavior(path).walk()


def test_wave_hello_runs_to_succeeded_in_a_launched_set():
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "run", "behaviors/wave_hello.yaml",
                           "--launch", "default"], capture_output=True, text=True, timeout=300, cwd=REPO)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "  < wave -> succeeded" in done.stdout and "wave_hello: succeeded" in done.stdout
