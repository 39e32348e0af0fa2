"""`rosco spy`: lcm-spy on our bus, able to decode every ROSCo type.

lcm-spy only decodes types it finds as compiled Java classes on CLASSPATH, so we
build a jar of our types (`lcm-gen -j`, `javac`, `jar`) once per version of the
.lcm files and keep it under $ROSCO_HOME/cache/spy/<hash>/.
"""
from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import lcmtypes

from rosco.bus import lcm_url
from rosco.errors import UserError
from rosco.paths import lcm_jar, lcm_tool, rosco_home

JAR_NAME = "rosco_lcmtypes.jar"
JDK_HINT = ("install one, e.g. on Debian/Ubuntu `sudo apt-get install default-jdk` "
            "(`default-jdk-headless` is enough for --build-only)")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("spy", help="watch the bus live in lcm-spy, with every ROSCo type decoded")
    p.add_argument("--build-only", action="store_true",
                   help="only build (or find in the cache) the jar of our types and print its path")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.build_only:
        print(build_types_jar())
        return 0
    _require_tools("java")
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise UserError("lcm-spy is a graphical tool and no display is set (DISPLAY is empty); run it on a "
                        "desktop or over `ssh -X`, or inspect traffic with `rosco log record` and `rosco log show`")
    jar = build_types_jar()
    url = lcm_url()
    spy = str(lcm_tool("lcm-spy"))
    print(f"lcm-spy on {url} with types from {jar}", file=sys.stderr)
    os.execve(spy, [spy, "--lcm-url", url, "--title-url"], dict(os.environ, CLASSPATH=spy_classpath(jar)))


def spy_classpath(jar: Path) -> str:
    """CLASSPATH for lcm-spy: our types, lcm.jar, then whatever the user already had."""
    return os.pathsep.join(filter(None, (str(jar), str(lcm_jar()), os.environ.get("CLASSPATH"))))


def build_types_jar(types_dir: Path | None = None, cache_root: Path | None = None) -> Path:
    """The jar of our LCM types, built only when the .lcm files or the lcm version changed.

    The jar is built in a temporary directory next to the cache and renamed into
    place, so a reader never sees a half-written jar and concurrent builds are harmless.
    """
    types_dir = Path(types_dir) if types_dir else Path(lcmtypes.__file__).parent
    sources = sorted(types_dir.glob("*.lcm"))
    if not sources:
        raise UserError(f"no .lcm files in {types_dir}")
    cache_root = Path(cache_root) if cache_root else rosco_home() / "cache" / "spy"
    final_dir = cache_root / _types_hash(sources)
    jar = final_dir / JAR_NAME
    if jar.is_file():
        return jar

    _require_tools("javac", "jar")
    cache_root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".build-", dir=cache_root) as tmp:
        work = Path(tmp)
        java_dir, classes_dir, out_dir = work / "java", work / "classes", work / "out"
        for d in (java_dir, classes_dir, out_dir):
            d.mkdir()
        _check_call([str(lcm_tool("lcm-gen")), "--java", "--jpath", str(java_dir), *map(str, sources)], "lcm-gen")
        java_files = sorted(str(p) for p in java_dir.rglob("*.java"))
        _check_call(["javac", "-nowarn", "-cp", str(lcm_jar()), "-d", str(classes_dir), *java_files], "javac")
        _check_call(["jar", "cf", str(out_dir / JAR_NAME), "-C", str(classes_dir), "."], "jar")
        try:
            out_dir.rename(final_dir)
        except OSError:
            if not jar.is_file():  # not a concurrent build that finished first
                raise
    return jar


def _types_hash(sources: list[Path]) -> str:
    """Names and contents of the .lcm files plus the lcm version: what the jar depends on."""
    digest = hashlib.sha256(f"lcm {importlib.metadata.version('lcm')}\0".encode())
    for source in sources:
        digest.update(source.name.encode() + b"\0" + source.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _require_tools(*names: str) -> None:
    missing = [name for name in names if shutil.which(name) is None]
    if missing:
        raise UserError(f"lcm-spy needs a Java JDK but {', '.join(missing)} not found on PATH; {JDK_HINT}")


def _check_call(cmd: list[str], what: str) -> None:
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        detail = " ".join((done.stderr or done.stdout).split())[:500]
        raise UserError(f"{what} failed while building the lcm-spy types jar: {detail}")
