"""`rosco spy`: the jar of our types that lcm-spy needs, built once per version of the .lcm files."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import lcmtypes
from rosco.spy import JAR_NAME, build_types_jar, spy_classpath

TYPES_DIR = Path(lcmtypes.__file__).parent

needs_jdk = pytest.mark.skipif(shutil.which("javac") is None or shutil.which("jar") is None,
                               reason="needs a Java JDK (javac, jar)")


def declared_structs(types_dir: Path) -> list[str]:
    """`package.struct` for every struct declared in the .lcm files, comments stripped."""
    names = []
    for source in sorted(types_dir.glob("*.lcm")):
        text = re.sub(r"//[^\n]*|/\*.*?\*/", "", source.read_text(), flags=re.S)
        package = re.search(r"^\s*package\s+([\w.]+)\s*;", text, flags=re.M)
        prefix = package.group(1) + "." if package else ""
        names += [prefix + name for name in re.findall(r"\bstruct\s+(\w+)", text)]
    return names


def top_level_classes(jar: Path) -> list[str]:
    with zipfile.ZipFile(jar) as archive:
        return [name[:-len(".class")].replace("/", ".") for name in archive.namelist()
                if name.endswith(".class") and "$" not in name]


def rosco(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True,
                          timeout=120, env=env)


@pytest.fixture(scope="module")
def cache_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("spy-cache")


@pytest.fixture(scope="module")
def built_jar(cache_root: Path) -> Path:
    """Built once for the module: a build takes seconds."""
    return build_types_jar(cache_root=cache_root)


@needs_jdk
def test_jar_has_one_top_level_class_per_struct(built_jar: Path) -> None:
    structs = declared_structs(TYPES_DIR)
    assert len(structs) >= 30
    assert sorted(top_level_classes(built_jar)) == sorted(structs)


@needs_jdk
def test_lcm_spy_finds_every_type_on_the_classpath_it_is_given(built_jar: Path, tmp_path: Path) -> None:
    # lcm-spy's own type scanner, run headless: the failure users meet is "Found 0 LCM types".
    probe = tmp_path / "SpyTypes.java"
    probe.write_text("public class SpyTypes { public static void main(String[] a) { new lcm.spy.LCMTypeDatabase(); } }\n")
    done = subprocess.run(["java", "-Djava.awt.headless=true", str(probe)], capture_output=True, text=True,
                          timeout=120, env=dict(os.environ, CLASSPATH=spy_classpath(built_jar)))
    found = re.search(r"Found (\d+) LCM types", done.stdout)
    assert found, done.stdout + done.stderr
    assert int(found.group(1)) == len(declared_structs(TYPES_DIR))


@needs_jdk
def test_build_only_caches_the_jar_under_rosco_home() -> None:
    first = rosco("spy", "--build-only")
    assert first.returncode == 0, first.stderr
    jar = Path(first.stdout.strip())
    cache = Path(os.environ["ROSCO_HOME"]) / "cache" / "spy"
    assert jar.name == JAR_NAME and jar.parent.parent == cache and jar.is_file()
    built_at = jar.stat().st_mtime_ns

    again = rosco("spy", "--build-only")
    assert again.returncode == 0, again.stderr
    assert Path(again.stdout.strip()) == jar
    assert jar.stat().st_mtime_ns == built_at, "the cached jar was rebuilt"
    assert [p.name for p in cache.iterdir()] == [jar.parent.name], "a temporary build directory was left behind"


@needs_jdk
def test_changing_a_type_builds_a_new_jar(built_jar: Path, cache_root: Path, tmp_path: Path) -> None:
    types_copy = tmp_path / "lcmtypes"
    types_copy.mkdir()
    for source in TYPES_DIR.glob("*.lcm"):
        shutil.copy(source, types_copy / source.name)
    built_at = built_jar.stat().st_mtime_ns
    assert build_types_jar(types_copy, cache_root) == built_jar, "identical types must share the cached jar"
    assert built_jar.stat().st_mtime_ns == built_at

    with (types_copy / "system.lcm").open("a") as f:
        f.write("\nstruct extra_probe_t\n{\n    int32_t value;\n}\n")
    changed = build_types_jar(types_copy, cache_root)
    assert changed != built_jar and changed.is_file() and built_jar.is_file()
    assert "lcmtypes.extra_probe_t" in top_level_classes(changed)
    assert sorted(top_level_classes(changed)) == sorted(declared_structs(types_copy))


def test_missing_jdk_is_a_one_line_error(tmp_path: Path) -> None:
    no_java = tmp_path / "empty-bin"
    no_java.mkdir()
    done = rosco("spy", "--build-only", env=dict(os.environ, PATH=str(no_java)))
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "JDK" in done.stderr and "default-jdk" in done.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the DISPLAY check is for X11/Wayland hosts")
@pytest.mark.skipif(shutil.which("java") is None, reason="needs java")
def test_spy_without_a_display_says_so() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = rosco("spy", env=env)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "display" in done.stderr
