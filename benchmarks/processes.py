"""The processes a benchmark launches for itself: on its own bus and ROSCo home, stopped after."""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

REPO = Path(__file__).resolve().parents[1]


def launch(url: str, home: Path, commands: list[list[str]], env: dict[str, str | None] | None = None
           ) -> list[subprocess.Popen]:
    """`python <args>` per command, each in its own process group, stderr in home/<module>.log.
    `env` adds variables (None removes one)."""
    full_env = dict(os.environ, LCM_DEFAULT_URL=url, ROSCO_HOME=str(home), PYTHONUNBUFFERED="1")
    for key, value in (env or {}).items():
        if value is None:
            full_env.pop(key, None)
        else:
            full_env[key] = value
    return [subprocess.Popen([sys.executable, *args], env=full_env, cwd=REPO, start_new_session=True,
                             stdout=subprocess.DEVNULL, stderr=open(home / f"{args[1]}.log", "w"))
            for args in commands]


def stop(procs: list[subprocess.Popen]) -> None:
    """SIGINT to each group in reverse start order, SIGKILL to one that does not stop in 5 s."""
    for proc in reversed(procs):
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=5)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()


@contextmanager
def private_set(commands: list[list[str]], env: dict[str, str | None] | None = None) -> Iterator[str]:
    """The processes on the caller's bus ($LCM_DEFAULT_URL) or a random private port, with a
    throw-away ROSCo home, for the with-block; yields the bus URL and stops them all after."""
    url = os.environ.get("LCM_DEFAULT_URL") or f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    with tempfile.TemporaryDirectory() as home:
        procs = launch(url, Path(home), commands, env)
        try:
            yield url
        finally:
            stop(procs)
