"""The states library (thesis 4.1.2.3) and stubs (3.2.2): saved nodes and saved starting points.

A library entry is one parameterized node (block + params), saved as YAML under
$ROSCO_HOME/library/, to add to behaviors or run directly. A stub is a saved behavior to start
a new one from (`rosco new FILE --from STUB`). Every write is atomic: a file is either the old
one or the new one, never half of each.
"""
from __future__ import annotations

import argparse
import difflib
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import yaml

from executive.behavior import BehaviorError, load_behavior
from rosco.errors import UserError
from rosco.paths import rosco_home

STUBS_DIR = Path(__file__).resolve().parents[1] / "behaviors" / "stubs"
NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,47}$")


def library_dir() -> Path:
    return rosco_home() / "library"


def write_atomically(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as out:
            out.write(text)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _check_name(name: str) -> str:
    if not NAME.match(name):
        raise UserError(f"'{name}' is not a usable name: start with a letter; letters, digits, _ and - only")
    return name


def _entry_path(name: str) -> Path:
    return library_dir() / f"{_check_name(name)}.yaml"


def entries() -> dict[str, Path]:
    return {p.stem: p for p in sorted(library_dir().glob("*.yaml"))}


def get(name: str) -> dict[str, Any]:
    path = _entry_path(name)
    if not path.is_file():
        close = difflib.get_close_matches(name, list(entries()), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else "; see `rosco library list`"
        raise UserError(f"no library entry '{name}'{hint}")
    return yaml.safe_load(path.read_text())


def add_from_behavior(name: str, file: Path, node: str) -> Path:
    """Copies a node (its block and parameters as written) of a behavior into the library."""
    behavior = load_behavior(file)
    states = dict(behavior.walk())
    if node not in states:
        raise UserError(f"{file}: no node '{node}'; nodes: {', '.join(states)}")
    raw = yaml.safe_load(file.read_text())
    spec = raw
    for part in node.split("/"):
        spec = spec["states"][part] if "states" in spec else spec["machine"]["states"][part]
    entry = {"format": 1, "name": name, "block": spec["block"], "params": spec.get("params") or {},
             "from": f"{file}:{node}"}
    if "machine" in spec:
        entry["machine"] = spec["machine"]
    path = _entry_path(name)
    write_atomically(path, yaml.safe_dump(entry, sort_keys=False))
    return path


def as_behavior(name: str) -> str:
    """A one-node behavior running the entry, to run it directly."""
    entry = get(name)
    outcomes = ["succeeded", "aborted", "timed_out", "detected_event"]
    state = {"block": entry["block"], "params": entry.get("params") or {}}
    if "machine" in entry:
        state["machine"] = entry["machine"]
    from executive.blocks import registry

    block = registry()[entry["block"]]
    state["transitions"] = {o: o if o in outcomes else "aborted" for o in block.all_outcomes() if o != "preempted"}
    return yaml.safe_dump({"format": 1, "name": name, "outcomes": outcomes, "start": name,
                           "states": {name: state}}, sort_keys=False)


def new_from_stub(file: Path, stub: str) -> Path:
    source = STUBS_DIR / f"{stub}.yaml"
    if not source.is_file():
        known = sorted(p.stem for p in STUBS_DIR.glob("*.yaml"))
        raise UserError(f"no stub '{stub}'; stubs: {', '.join(known)}")
    if file.exists():
        raise UserError(f"{file} exists already: choose another name (nothing was written)")
    data = yaml.safe_load(source.read_text())
    data["name"] = file.stem
    data["description"] = f"started from the {stub} stub"
    # The stub's includes are relative to the stubs folder: keep them pointing there.
    for spec in data.get("states", {}).values():
        if spec.get("block") == "state_machine" and "file" in (spec.get("params") or {}):
            spec["params"]["file"] = os.path.relpath(STUBS_DIR / spec["params"]["file"], file.parent.resolve())
    write_atomically(file, yaml.safe_dump(data, sort_keys=False))
    return file


def register(subparsers: argparse._SubParsersAction) -> None:
    lib = subparsers.add_parser("library", help="the states library: saved nodes to reuse or run")
    sub = lib.add_subparsers(dest="library_command", metavar="COMMAND", required=True)
    add = sub.add_parser("add", help="save a node of a behavior under a name")
    add.add_argument("name")
    add.add_argument("--from", dest="file", type=Path, required=True, help="the behavior file")
    add.add_argument("--node", required=True, help="the node's path in it, e.g. grasp or situate/refine")
    add.set_defaults(func=lambda a: print(f"saved {add_from_behavior(_check_name(a.name), a.file, a.node)}"))
    sub.add_parser("list", help="the saved nodes").set_defaults(func=_list)
    show = sub.add_parser("show", help="a saved node")
    show.add_argument("name")
    show.set_defaults(func=lambda a: print(yaml.safe_dump(get(a.name), sort_keys=False), end=""))
    remove = sub.add_parser("remove", help="delete a saved node")
    remove.add_argument("name")
    remove.set_defaults(func=_remove)
    run = sub.add_parser("run", help="run a saved node directly on the executive")
    run.add_argument("name")
    run.set_defaults(func=_run)
    new = subparsers.add_parser("new", help="start a new behavior file from a stub")
    new.add_argument("file", type=Path)
    new.add_argument("--from", dest="stub", default="situate", help="the stub (default: situate)")
    new.set_defaults(func=lambda a: print(f"wrote {new_from_stub(a.file, a.stub)}"))


def _list(_args: argparse.Namespace) -> int:
    for name, path in entries().items():
        entry = yaml.safe_load(path.read_text())
        print(f"{name:<24} {entry.get('block', '?'):<18} {entry.get('from', '')}")
    return 0


def _remove(args: argparse.Namespace) -> int:
    get(args.name)
    _entry_path(args.name).unlink()
    print(f"removed '{args.name}'")
    return 0


def _run(args: argparse.Namespace) -> int:
    from executive.cli import run_behavior

    path = library_dir() / ".runs" / f"{_check_name(args.name)}.yaml"
    write_atomically(path, as_behavior(args.name))
    try:
        load_behavior(path)
    except BehaviorError as err:
        raise UserError(f"library entry '{args.name}' is no longer valid:\n{err}") from None
    return run_behavior(argparse.Namespace(file=path, node=None, step=False, launch=None, deployment=None,
                                           home="default"))
