"""Where ROSCo keeps its files, and where the lcm wheel keeps its tools."""
from __future__ import annotations

import os
from pathlib import Path

import lcm

from rosco.errors import UserError

_LCM_PREFIX = Path(lcm.__file__).resolve().parent.parent  # site-packages: bin/, share/java/


def rosco_home() -> Path:
    """$ROSCO_HOME (default ~/.rosco): logs of launched sets, caches, per-home data."""
    return Path(os.environ.get("ROSCO_HOME") or Path.home() / ".rosco").expanduser()


def lcm_tool(name: str) -> Path:
    """The lcm wheel's own program, not its Python wrapper (which would not pass on our signals)."""
    path = _LCM_PREFIX / "bin" / name
    if not path.is_file():
        raise UserError(f"{name} not found at {path}; reinstall the `lcm` Python package")
    return path


def lcm_jar() -> Path:
    """The lcm.jar shipped in the lcm wheel: javac needs it to compile our types, lcm-spy to run."""
    path = _LCM_PREFIX / "share" / "java" / "lcm.jar"
    if not path.is_file():
        raise UserError(f"lcm.jar not found at {path}; reinstall the `lcm` Python package")
    return path
