"""Launch files: YAML describing a process set, checked completely before anything starts.

Every problem becomes one line `FILE:LINE: process 'NAME': field 'FIELD': what is wrong; what
to do`, so a user can fix a file in one pass. The file is read by rosco.yamlfile (safe,
bounded, duplicate keys refused) and validated by the LaunchFile model through rosco.schema;
`json_schema(LaunchFile)` documents the format.
"""
from __future__ import annotations

import argparse

import importlib.util
import os
import re
import shlex
import shutil
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator

from rosco import yamlfile
from rosco.errors import UserError
from rosco.schema import FieldError, FiniteFloat, Loc, Place, SchemaError, StrictModel, line_of, validate

EMBEDDED_DIR = Path(__file__).resolve().parent
DEFAULT_SHUTDOWN_TIMEOUT_S = 5.0
DEFAULT_RESPAWN_DELAY_S = 1.0
DEFAULT_MAX_RESPAWNS = 3
# Names end up in log file and folder names, so keep them to portable file-name characters.
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_MODULE_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_ENV_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_EXPECT = "a launch set: a mapping with a 'name' and a list of 'processes'"


class LaunchFileError(SchemaError):
    """All the problems of one launch file; each is a self-contained line."""


@dataclass(frozen=True)
class ProcessSpec:
    """One process of a set, as validated from its launch file."""

    name: str
    module: str | None = None
    cmd: tuple[str, ...] | None = None
    args: tuple[str, ...] = ()
    env: dict[str, str] = field(default_factory=dict)
    respawn: bool = False
    respawn_delay: float = DEFAULT_RESPAWN_DELAY_S
    max_respawns: int = DEFAULT_MAX_RESPAWNS
    required: bool = False
    cwd: Path | None = None
    line: int = 0

    def argv(self, python: str = sys.executable) -> list[str]:
        """The command line; `python` is the interpreter a `module` process runs under."""
        base = [python, "-m", self.module] if self.module else list(self.cmd or ())
        return base + list(self.args)


@dataclass(frozen=True)
class LaunchSet:
    """A validated launch file: what to start, and how to reach and stop it."""

    name: str
    source: Path
    processes: tuple[ProcessSpec, ...]
    lcm_url: str | None = None
    shutdown_timeout: float = DEFAULT_SHUTDOWN_TIMEOUT_S

    def process(self, name: str) -> ProcessSpec:
        return next(p for p in self.processes if p.name == name)


def embedded_sets() -> dict[str, Path]:
    """The launch sets shipped inside the package, by name."""
    return {path.stem: path for path in sorted(EMBEDDED_DIR.glob("*.yaml"))}


def find_launch_file(name_or_path: str | Path) -> Path:
    """An existing file path wins; otherwise the name of an embedded set."""
    path = Path(name_or_path).expanduser()
    if path.is_file():
        return path
    embedded = embedded_sets()
    if str(name_or_path) in embedded:
        return embedded[str(name_or_path)]
    if path.suffix in (".yaml", ".yml") or os.sep in str(name_or_path):
        raise UserError(f"launch file '{name_or_path}' not found; check the path")
    raise UserError(f"no launch set named '{name_or_path}'; use one of: {', '.join(embedded)}, "
                    f"or give the path of a launch file (.yaml)")


def load_launch_set(name_or_path: str | Path, check_modules: bool = True) -> LaunchSet:
    """Reads and validates a launch file; raises LaunchFileError listing every problem."""
    path = find_launch_file(name_or_path)
    try:
        data = yamlfile.load(path, expect=_EXPECT)
        launch_file = validate(LaunchFile, data, path, context={"check_modules": check_modules},
                               place=_process_place(data))
    except (yamlfile.YamlFileError, SchemaError) as err:
        raise LaunchFileError(err.problems) from None
    return LaunchSet(name=launch_file.name, source=path, lcm_url=launch_file.lcm_url,
                     shutdown_timeout=launch_file.shutdown_timeout,
                     processes=tuple(process.spec() for process in launch_file.processes))


def _process_place(data: Any) -> Place:
    """Names a process by its name when it has a good one, else by its position (#1)."""
    def place(loc: Loc) -> str | None:
        if len(loc) != 2 or loc[0] != "processes" or not isinstance(loc[1], int):
            return None
        item = data["processes"][loc[1]]
        name = item.get("name") if isinstance(item, dict) else None
        good = isinstance(name, str) and _NAME_RE.match(name)
        return f"process '{name}'" if good else f"process #{loc[1] + 1}"
    return place


# --- the format ------------------------------------------------------------------------------

def _name(value: Any) -> str:
    if not isinstance(value, str) or not _NAME_RE.match(value):
        raise ValueError(f"must be a word of letters, digits, '_', '-' or '.' (it names log "
                         f"files), got {value!r}")
    return value


def _word(value: Any) -> str:
    """Text, or a number as text (YAML reads `10` as an int)."""
    if isinstance(value, str):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return str(value)
    raise ValueError(f"must be text or a number, got {value!r}; quote it")


def _env_name(value: Any) -> Any:
    """Checks names; other keys go on to the strict text check ("must be text")."""
    if not isinstance(value, str):
        return value
    if not _ENV_NAME_RE.match(value):
        raise ValueError(f"{value!r} is not a valid variable name (letters, digits, '_')")
    if value == "LCM_DEFAULT_URL":
        raise ValueError("LCM_DEFAULT_URL is set for the whole set; use the top-level 'lcm_url' "
                         "(or --lcm-url) instead")
    return value


Name = Annotated[str, BeforeValidator(_name)]
Word = Annotated[str, BeforeValidator(_word)]
EnvName = Annotated[str, BeforeValidator(_env_name)]


@contextmanager
def _import_path(directory: Path) -> Iterator[None]:
    """Looks modules up the way `python -m` will in the child: its cwd first on sys.path."""
    sys.path.insert(0, str(directory))
    try:
        yield
    finally:
        sys.path.remove(str(directory))


def _module_findable(module: str, cwd: Path) -> bool:
    with _import_path(cwd):
        try:
            return importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            return False


class ProcessFile(StrictModel):
    """One entry of `processes`. Fields are checked in this order: cwd and env come before
    module and cmd, which are looked up from them."""

    name: Name = Field(description="a name for every process (letters, digits, '_', '-', '.')")
    cwd: Path | None = Field(None, description="the directory the process runs in (relative "
                                               "paths start at the launch file's folder)")
    env: dict[EnvName, Word] = Field(default_factory=dict,
                                     description="a mapping of variable names to values")
    module: str | None = Field(None, description="a Python module to run with python -m")
    cmd: list[str] | None = Field(None, description="a command line (text) or a list of words")
    args: list[Word] = Field(default_factory=list,
                             description="a list of words, such as [--rate, '10']")
    respawn: bool = Field(False, description="true to restart the process when it exits")
    respawn_delay: FiniteFloat = Field(DEFAULT_RESPAWN_DELAY_S, ge=0,
                                       description="the seconds to wait before a restart")
    max_respawns: int = Field(DEFAULT_MAX_RESPAWNS, description="the restarts allowed: a whole "
                              "number >= 0, or -1 for unlimited")
    required: bool = Field(False, description="true to stop the whole set when this process "
                                              "exits")

    @field_validator("cwd", mode="before")
    @classmethod
    def _directory(cls, value: Any, info: ValidationInfo) -> Path:
        if not isinstance(value, str) or not value:
            raise ValueError(f"must be a directory path, got {value!r}")
        cwd = (info.context["source"].parent / Path(value).expanduser()).resolve()
        if not cwd.is_dir():
            raise ValueError(f"directory {cwd} does not exist; create it or fix the path "
                             f"(relative paths start at the launch file's folder)")
        return cwd

    @field_validator("module")
    @classmethod
    def _findable(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is None:
            return None
        if not _MODULE_RE.match(value):
            raise ValueError(f"must be a dotted Python module name such as "
                             f"'services.diagnostics', got {value!r}")
        cwd = info.data.get("cwd") or Path.cwd()
        if info.context.get("check_modules", True) and not _module_findable(value, cwd):
            raise ValueError(f"Python module '{value}' cannot be found from {cwd}; check the "
                             f"spelling, install the package or set 'cwd'")
        return value

    @field_validator("cmd", mode="before")
    @classmethod
    def _command_line(cls, value: Any, info: ValidationInfo) -> list[str] | None:
        if value is None:
            return None
        if isinstance(value, str):
            try:
                argv = shlex.split(value)
            except ValueError as err:
                raise ValueError(f"cannot be split into words ({err}); check the quotes") from None
        elif isinstance(value, list):
            argv = []
            for index, item in enumerate(value):
                try:
                    argv.append(_word(item))
                except ValueError as err:
                    raise FieldError(f"every item {err}", index) from None
        else:
            raise ValueError(  # noqa: TRY004 - pydantic reports only ValueErrors as problems
                f"must be a command line (text) or a list of words, got {value!r}")
        if not argv:
            raise ValueError("is empty; give the program to run and its arguments")
        program, cwd = argv[0], info.data.get("cwd") or Path.cwd()
        found = (shutil.which(program, path=info.data.get("env", {}).get("PATH"))
                 if os.sep not in program else os.access(cwd / program, os.X_OK))
        if not found:
            raise ValueError(f"program '{program}' is not an executable on PATH; install it or "
                             f"give its full path")
        return argv

    @field_validator("max_respawns")
    @classmethod
    def _restarts(cls, value: int) -> int:
        if value < -1:
            raise ValueError(f"must be a whole number >= 0, or -1 for unlimited restarts, got "
                             f"{value!r}")
        return value

    @model_validator(mode="after")
    def _one_command(self) -> ProcessFile:
        if self.module is not None and self.cmd is not None:
            raise FieldError("give either 'module' (a Python module to run with python -m) or "
                             "'cmd' (a command line), not both", "cmd")
        if self.module is None and self.cmd is None:
            raise FieldError("is missing; give 'module' (a Python module to run with python -m) "
                             "or 'cmd' (a command line)", "module")
        if self.respawn and self.required:
            raise FieldError("a process cannot be both required and respawned: required stops "
                             "the set when it exits; choose one", "required")
        return self

    def spec(self) -> ProcessSpec:
        return ProcessSpec(name=self.name, module=self.module,
                           cmd=tuple(self.cmd) if self.cmd is not None else None,
                           args=tuple(self.args), env=dict(self.env), respawn=self.respawn,
                           respawn_delay=self.respawn_delay, max_respawns=self.max_respawns,
                           required=self.required, cwd=self.cwd, line=line_of(self))


class LaunchFile(StrictModel):
    """A launch file: the set's name, how to reach and stop it, and its processes."""

    name: Name = Field(description="a name for the launch set (letters, digits, '_', '-', '.')")
    lcm_url: str | None = Field(None, description="the LCM URL of the whole set")
    shutdown_timeout: FiniteFloat = Field(DEFAULT_SHUTDOWN_TIMEOUT_S, gt=0,
                                          description="the seconds to wait for processes to stop")
    processes: list[ProcessFile] = Field(min_length=1, description="a non-empty list of "
                                         "processes, each a mapping with a 'name' and a "
                                         "'module' or a 'cmd'")

    @field_validator("lcm_url", mode="before")
    @classmethod
    def _url(cls, value: Any) -> Any:
        if value is not None and not (isinstance(value, str) and "://" in value):
            raise ValueError(f"must be an LCM URL such as 'udpm://239.255.76.67:7667?ttl=0', got "
                             f"{value!r}")
        return value

    @model_validator(mode="after")
    def _unique_names(self) -> LaunchFile:
        first: dict[str, int] = {}
        for index, process in enumerate(self.processes):
            if process.name in first:
                raise FieldError(f"'{process.name}' is already the name of the process at line "
                                 f"{first[process.name]}; give each process its own name",
                                 "processes", index, "name")
            first[process.name] = line_of(process)
        return self


def real_time_factor(text: str) -> str:
    """'max' or a number > 0, as sim_bridge takes it from $ROSCO_RTF."""
    if text != "max":
        try:
            ok = float(text) > 0
        except ValueError:
            ok = False
        if not ok:
            raise argparse.ArgumentTypeError(f"takes a number > 0 or 'max', not {text!r}")
    return text
