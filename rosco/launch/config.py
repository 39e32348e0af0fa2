"""Launch files: YAML describing a process set, checked completely before anything starts.

Every problem becomes one line `FILE:LINE: process 'NAME': field 'FIELD': what is wrong; what
to do`, so a user can fix a file in one pass. Line numbers come from the YAML nodes (a
SafeLoader subclass records where every key and list item sits); loading stays safe-only.
"""
from __future__ import annotations

import difflib
import importlib.util
import os
import re
import shlex
import shutil
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import yaml

from rosco.errors import UserError
from rosco.yamlfile import LineDict, LineList, LineLoader, yaml_problem

EMBEDDED_DIR = Path(__file__).resolve().parent
TOP_FIELDS = ("name", "lcm_url", "shutdown_timeout", "processes")
PROCESS_FIELDS = ("name", "module", "cmd", "args", "env", "respawn", "respawn_delay",
                  "max_respawns", "required", "cwd")
DEFAULT_SHUTDOWN_TIMEOUT_S = 5.0
DEFAULT_RESPAWN_DELAY_S = 1.0
DEFAULT_MAX_RESPAWNS = 3
# Names end up in log file and folder names, so keep them to portable file-name characters.
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_MODULE_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_ENV_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class LaunchFileError(UserError):
    """All the problems of one launch file; each is a self-contained line."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        super().__init__("\n".join(problems))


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
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise UserError(f"{path}: cannot read the launch file: {err}") from err
    try:
        data = yaml.load(text, Loader=LineLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as err:
        raise LaunchFileError([yaml_problem(path, err)]) from err
    return _Checker(path, check_modules).launch_set(data)


# --- validation ------------------------------------------------------------------------------

def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _kind(value: Any) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return "text" if isinstance(value, str) else f"the value {value!r}"


def _scalar_text(value: Any) -> str | None:
    """Strings and numbers as text (YAML reads `10` as an int); None for anything else."""
    if isinstance(value, str):
        return value
    return str(value) if _is_number(value) else None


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


class _Checker:
    """Walks the loaded YAML once, collecting every problem before giving up."""

    def __init__(self, path: Path, check_modules: bool) -> None:
        self.path = path
        self.check_modules = check_modules
        self._problems: list[tuple[int, str]] = []

    @property
    def problems(self) -> list[str]:
        """In file order, so they read top to bottom like the file."""
        return [text for _, text in sorted(self._problems, key=lambda p: p[0])]

    def problem(self, line: int, what: str, process: str | None = None,
                field_name: str | None = None) -> None:
        where = f"{self.path}:{line}:"
        if process:
            where += f" process {process}:"
        if field_name:
            where += f" field '{field_name}':"
        self._problems.append((line, f"{where} {what}"))

    def launch_set(self, data: Any) -> LaunchSet:
        if data is None:
            raise LaunchFileError([f"{self.path}:1: the launch file is empty; give it a 'name' "
                                   f"and a list of 'processes'"])
        if not isinstance(data, LineDict):
            raise LaunchFileError([f"{self.path}:1: a launch file is a mapping with 'name' and "
                                   f"'processes', not {_kind(data)}"])
        self.unknown_and_duplicate_keys(data, TOP_FIELDS, None)
        name = self.name_field(data, None, "the launch set", data.line)
        lcm_url = data.get("lcm_url")
        if lcm_url is not None and not (isinstance(lcm_url, str) and "://" in lcm_url):
            self.problem(data.key_lines["lcm_url"], f"must be an LCM URL such as "
                         f"'udpm://239.255.76.67:7667?ttl=0', got {lcm_url!r}", None, "lcm_url")
            lcm_url = None
        timeout = self.number(data, "shutdown_timeout", DEFAULT_SHUTDOWN_TIMEOUT_S, None,
                              positive=True, hint="the seconds to wait for processes to stop")
        processes = self.processes(data)
        if self.problems:
            raise LaunchFileError(self.problems)
        return LaunchSet(name=name or "", source=self.path, processes=tuple(processes),
                         lcm_url=lcm_url, shutdown_timeout=timeout)

    def unknown_and_duplicate_keys(self, mapping: LineDict, allowed: tuple[str, ...],
                                   process: str | None) -> None:
        for key, line in mapping.duplicates:
            self.problem(line, "appears twice in the same mapping; keep only one", process, str(key))
        for key in mapping:
            if key in allowed:
                continue
            close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
            advice = f"did you mean '{close[0]}'?" if close else f"allowed fields: {', '.join(allowed)}"
            self.problem(mapping.key_lines[key], f"unknown field; {advice}", process, str(key))

    def name_field(self, mapping: LineDict, process: str | None, what: str,
                   line: int) -> str | None:
        if "name" not in mapping:
            self.problem(line, f"is missing; give {what} a name (letters, digits, '_', '-', '.')",
                         process, "name")
            return None
        value = mapping["name"]
        if not isinstance(value, str) or not _NAME_RE.match(value):
            self.problem(mapping.key_lines["name"], f"must be a word of letters, digits, '_', '-' or "
                         f"'.' (it names log files), got {value!r}", process, "name")
            return None
        return value

    def number(self, mapping: LineDict, key: str, default: float, process: str | None,
               positive: bool, hint: str) -> float:
        if key not in mapping:
            return default
        value = mapping[key]
        bound = "> 0" if positive else ">= 0"
        if not _is_number(value) or (value <= 0 if positive else value < 0):
            self.problem(mapping.key_lines[key], f"must be a number {bound}, got {value!r}; set it "
                         f"to {hint}", process, key)
            return default
        return float(value)

    def boolean(self, mapping: LineDict, key: str, process: str) -> bool:
        value = mapping.get(key, False)
        if not isinstance(value, bool):
            self.problem(mapping.key_lines[key], f"must be true or false, got {value!r}", process, key)
            return False
        return value

    def processes(self, data: LineDict) -> list[ProcessSpec]:
        if "processes" not in data:
            self.problem(data.line, "is missing; list the processes to start", None, "processes")
            return []
        items = data["processes"]
        line = data.key_lines["processes"]
        if not isinstance(items, LineList) or not items:
            self.problem(line, "must be a non-empty list of processes, each a mapping with a 'name' "
                         "and a 'module' or a 'cmd'", None, "processes")
            return []
        specs: list[ProcessSpec] = []
        first_line: dict[str, int] = {}
        for index, (item, item_line) in enumerate(zip(items, items.item_lines), start=1):
            label = f"#{index}"
            if not isinstance(item, LineDict):
                self.problem(item_line, f"must be a mapping with 'name' and 'module' or 'cmd', got "
                             f"{item!r}", label)
                continue
            name, spec = self.process(item, label)
            if name in first_line:
                self.problem(item.key_lines["name"], f"'{name}' is already the name of the "
                             f"process at line {first_line[name]}; give each process its own "
                             f"name", f"'{name}'", "name")
            elif name is not None:
                first_line[name] = item.line
            if spec is not None:
                specs.append(spec)
        return specs

    def process(self, item: LineDict, label: str) -> tuple[str | None, ProcessSpec | None]:
        """The process's name (for duplicate checks) and its spec, None if it has problems."""
        before = len(self._problems)
        name = self.name_field(item, label, "every process", item.line)
        who = f"'{name}'" if name else label
        self.unknown_and_duplicate_keys(item, PROCESS_FIELDS, who)
        cwd = self.cwd(item, who)
        module, cmd = self.command(item, who, cwd)
        args = self.text_list(item, "args", who)
        env = self.env(item, who)
        respawn = self.boolean(item, "respawn", who)
        required = self.boolean(item, "required", who)
        if respawn and required:
            self.problem(item.key_lines["required"], "a process cannot be both required and "
                         "respawned: required stops the set when it exits; choose one", who,
                         "required")
        delay = self.number(item, "respawn_delay", DEFAULT_RESPAWN_DELAY_S, who, positive=False,
                            hint="the seconds to wait before a restart")
        max_respawns = item.get("max_respawns", DEFAULT_MAX_RESPAWNS)
        if not isinstance(max_respawns, int) or isinstance(max_respawns, bool) or max_respawns < -1:
            self.problem(item.key_lines["max_respawns"], f"must be a whole number >= 0, or -1 for "
                         f"unlimited restarts, got {max_respawns!r}", who, "max_respawns")
            max_respawns = DEFAULT_MAX_RESPAWNS
        if len(self._problems) > before or name is None:
            return name, None
        return name, ProcessSpec(name=name, module=module, cmd=cmd, args=args, env=env, respawn=respawn,
                           respawn_delay=delay, max_respawns=max_respawns, required=required,
                           cwd=cwd if "cwd" in item else None, line=item.line)

    def cwd(self, item: LineDict, who: str) -> Path:
        """The directory the process runs in; relative paths start at the launch file."""
        if "cwd" not in item:
            return Path.cwd()
        value = item["cwd"]
        if not isinstance(value, str) or not value:
            self.problem(item.key_lines["cwd"], f"must be a directory path, got {value!r}", who, "cwd")
            return Path.cwd()
        cwd = (self.path.parent / Path(value).expanduser()).resolve()
        if not cwd.is_dir():
            self.problem(item.key_lines["cwd"], f"directory {cwd} does not exist; create it or fix "
                         f"the path (relative paths start at the launch file's folder)", who, "cwd")
        return cwd

    def command(self, item: LineDict, who: str,
                cwd: Path) -> tuple[str | None, tuple[str, ...] | None]:
        has_module, has_cmd = "module" in item, "cmd" in item
        if has_module and has_cmd:
            self.problem(item.key_lines["cmd"], "give either 'module' (a Python module to run with "
                         "python -m) or 'cmd' (a command line), not both", who, "cmd")
            return None, None
        if not has_module and not has_cmd:
            self.problem(item.line, "is missing; give 'module' (a Python module to run with "
                         "python -m) or 'cmd' (a command line)", who, "module")
            return None, None
        if has_module:
            return self.module(item, who, cwd), None
        return None, self.cmd(item, who, cwd)

    def module(self, item: LineDict, who: str, cwd: Path) -> str | None:
        value, line = item["module"], item.key_lines["module"]
        if not isinstance(value, str) or not _MODULE_RE.match(value):
            self.problem(line, f"must be a dotted Python module name such as "
                         f"'services.diagnostics', got {value!r}", who, "module")
            return None
        if self.check_modules and not _module_findable(value, cwd):
            self.problem(line, f"Python module '{value}' cannot be found from {cwd}; check the "
                         f"spelling, install the package or set 'cwd'", who, "module")
        return value

    def cmd(self, item: LineDict, who: str, cwd: Path) -> tuple[str, ...] | None:
        value, line = item["cmd"], item.key_lines["cmd"]
        if isinstance(value, str):
            try:
                argv = shlex.split(value)
            except ValueError as err:
                self.problem(line, f"cannot be split into words ({err}); check the quotes", who, "cmd")
                return None
        elif isinstance(value, LineList):
            argv = self.text_list(item, "cmd", who)
            if argv is None:
                return None
        else:
            self.problem(line, f"must be a command line (text) or a list of words, got {value!r}",
                         who, "cmd")
            return None
        if not argv:
            self.problem(line, "is empty; give the program to run and its arguments", who, "cmd")
            return None
        program = argv[0]
        path_var = item["env"].get("PATH") if isinstance(item.get("env"), dict) else None
        found = (shutil.which(program, path=path_var) if os.sep not in program
                 else os.access(cwd / program, os.X_OK))
        if not found:
            self.problem(line, f"program '{program}' is not an executable on PATH; install it or "
                         f"give its full path", who, "cmd")
        return tuple(argv)

    def text_list(self, item: LineDict, key: str, who: str) -> tuple[str, ...] | None:
        """A list of strings (numbers allowed and turned into text)."""
        if key not in item:
            return ()
        value, line = item[key], item.key_lines[key]
        if not isinstance(value, LineList):
            self.problem(line, f"must be a list of words, such as [--rate, '10'], got {value!r}",
                         who, key)
            return None
        words = []
        for element, element_line in zip(value, value.item_lines):
            text = _scalar_text(element)
            if text is None:
                self.problem(element_line, f"every item must be text or a number, got {element!r}; "
                             f"quote it", who, key)
                return None
            words.append(text)
        return tuple(words)

    def env(self, item: LineDict, who: str) -> dict[str, str]:
        if "env" not in item:
            return {}
        value = item["env"]
        if not isinstance(value, LineDict):
            self.problem(item.key_lines["env"], f"must be a mapping of variable names to values, "
                         f"got {value!r}", who, "env")
            return {}
        env: dict[str, str] = {}
        for key, raw in value.items():
            line = value.key_lines[key]
            text = _scalar_text(raw)
            if not isinstance(key, str) or not _ENV_NAME_RE.match(key):
                self.problem(line, f"{key!r} is not a valid variable name (letters, digits, '_')",
                             who, "env")
            elif key == "LCM_DEFAULT_URL":
                self.problem(line, "LCM_DEFAULT_URL is set for the whole set; use the top-level "
                             "'lcm_url' (or --lcm-url) instead", who, "env")
            elif text is None:
                self.problem(line, f"{key} must be text or a number, got {raw!r}; quote it", who,
                             "env")
            else:
                env[key] = text
        return env
