"""The states library (thesis 4.1.2.3) and stubs (3.2.2): saved nodes and saved starting points.

A library entry is one parameterized node (block + params, and a container's child machine),
saved as YAML under $ROSCO_HOME/library/, to run in behaviors (a node `library: NAME`, checked
by executive.behavior) or directly. A stub is a saved behavior to start a new one from
(`rosco new FILE --from STUB`): copied as text, so its comments stay. Entries and stubs are
read only from their own folders (a link that leads out is refused, executive.confine); the
files an entry or a new behavior includes are kept pointing where they pointed, and are
checked again when loaded. Every write is atomic: a file is either the old one or the new one,
never half of each; an entry is replaced only when asked (--force).
"""
from __future__ import annotations

import argparse
import difflib
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import yaml

from executive import confine
from executive.behavior import ENTRY, BehaviorError, entry_node, load_behavior
from executive.blocks import registry
from executive.confine import ENTRY_NAME as NAME
from executive.confine import LINK_OUT, STUBS_DIR, library_dir
from executive.params import yaml_text
from rosco.errors import UserError
from rosco.files import write_file_atomically
from rosco.yamlfile import load

FLOW_WIDTH = 100   # a list or mapping of plain values this short is shown on one line, as behaviors write it


def _check_name(name: str, what: str = "name") -> str:
    if not NAME.match(name):
        raise UserError(f"'{name}' is not a usable {what}: start with a letter; letters, digits, _ and - only, "
                        "at most 48 (nothing was written)")
    return name


def _in_library(*parts: str) -> Path:
    """A path in the library folder, whose folder really is in it (no link leading out)."""
    path = library_dir().joinpath(*parts)
    try:
        confine.resolve_inside(path.parent, [library_dir()], "library files may be in", remedy=LINK_OUT)
    except confine.OutsideRoots as err:
        raise err.at(f"library folder {path.parent}") from None
    return path


def _entry_path(name: str) -> Path:
    return _in_library(f"{_check_name(name)}.yaml")


def entries() -> dict[str, Path]:
    return {p.stem: p for p in sorted(library_dir().glob("*.yaml"))}


def _missing(name: str) -> UserError:
    close = difflib.get_close_matches(name, list(entries()), n=1)
    hint = f"; did you mean '{close[0]}'?" if close else "; see `rosco library list`"
    return UserError(f"no library entry '{name}'{hint}")


def _read_entry(name: str, path: Path) -> dict[str, Any]:
    """An entry's data, read only if it is a file in the library folder and names a known block."""
    try:
        confine.library_entry(name)
    except confine.OutsideRoots as err:
        raise err.at(f"library entry '{name}'") from None
    data = load(path, expect=ENTRY)
    block = data.get("block")
    if not isinstance(block, str) or block not in registry():
        line = data.key_lines.get("block", data.line)
        raise UserError(f"{path}:{line}: field 'block': unknown block {block!r}; see `rosco blocks`, or "
                        f"`rosco library remove {name}`")
    return _plain(data)


def get(name: str) -> dict[str, Any]:
    path = _entry_path(name)
    if not os.path.lexists(path):
        raise _missing(name)
    return _read_entry(name, path)


def add_from_behavior(name: str, file: Path, node: str, force: bool = False) -> Path:
    """Copies a node (its block and parameters as written) of a behavior into the library; a node
    that runs a library entry is saved as a copy of that entry. An entry of that name is
    replaced only with `force`.

    Files it includes are saved as absolute paths, so the entry means the same from the library."""
    path = _entry_path(name)
    if os.path.lexists(path) and not force:
        raise UserError(f"library entry '{name}' exists already ({path}): add --force to replace it, or choose "
                        "another name (nothing was written)")
    behavior = load_behavior(file)
    states = dict(behavior.walk())
    if node not in states:
        raise UserError(f"{file}: no node '{node}'; nodes: {', '.join(states)}")
    spec: Any = load(file)
    parts = node.split("/")
    for depth, part in enumerate(parts):
        spec = (spec["states"] if "states" in spec else spec["machine"]["states"])[part]
        inner = depth < len(parts) - 1
        if inner and "library" in spec:
            raise UserError(f"{file}: node '{node}' is in library entry '{spec['library']}', which '{part}' runs: "
                            f"save --node {'/'.join(parts[:depth + 1])} whole, or add it from a behavior file "
                            "that holds it")
        if inner and spec.get("block") == "state_machine":
            raise UserError(f"{file}: node '{node}' is in the file '{part}' includes ({spec['params']['file']}): "
                            f"add it from that file, --node {'/'.join(parts[depth + 1:])}")
    base = file.parent
    if "library" in spec:   # the entry it runs, whose includes are relative to the library folder
        spec, base = get(spec["library"]), library_dir()
    entry = {"format": 1, "name": name, "block": spec["block"], "params": _plain(spec.get("params") or {})}
    if "machine" in spec:
        entry["machine"] = _plain(spec["machine"])
    entry["from"] = f"{file}:{node}"
    _map_includes(entry, lambda included: str((base / included).resolve()))
    write_file_atomically(path, readable_yaml(entry).encode())
    return path


def show(name: str) -> str:
    """An entry as YAML people read (short lists on one line), then the outcomes to wire when a
    behavior runs it; BehaviorError when the entry does not check on its own."""
    entry = get(name)
    outcomes = ", ".join(o for o in entry_node(name).outcomes if o != "preempted")
    return (f"{readable_yaml(entry)}# in a behavior: a node `library: {name}` with transitions for {outcomes} "
            "(preempted goes up by itself)\n")


class _Readable(yaml.SafeDumper):
    """Block style for structure, flow style for short lists and mappings of plain values."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)   # a list's items indented under its key, as behaviors write them


def _flow(value: list | dict) -> bool:
    """On one line: a list of plain values, or a mapping of plain values and such lists, that fits in
    FLOW_WIDTH (a key frame, a waypoint, a block's few parameters)."""
    def plain(item: Any) -> bool:
        return not isinstance(item, (dict, list))

    if isinstance(value, dict):
        simple = all(plain(v) or isinstance(v, list) and all(map(plain, v)) for v in value.values())
    else:
        simple = all(map(plain, value))
    return simple and len(yaml_text(value)) <= FLOW_WIDTH


class _Root(dict):
    """The top mapping of a file: always in block style."""


_Readable.add_representer(list, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=_flow(v)))
_Readable.add_representer(dict, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v, flow_style=_flow(v)))
_Readable.add_representer(_Root, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v, flow_style=False))


def readable_yaml(data: dict[str, Any]) -> str:
    """`data` as YAML in the style behavior files are written: `right: [-30, -20, -90, ...]`."""
    return yaml.dump(_Root(data), Dumper=_Readable, sort_keys=False, allow_unicode=True, width=FLOW_WIDTH)


def as_behavior(name: str) -> str:
    """A one-node behavior running the entry, to run it directly."""
    entry = get(name)
    outcomes = ["succeeded", "aborted", "timed_out", "detected_event"]
    state = {"block": entry["block"], "params": entry.get("params") or {}}
    if "machine" in entry:
        state["machine"] = entry["machine"]
    # An entry's includes are absolute, or relative to the library folder (written by hand).
    _map_includes(state, lambda included: str(library_dir() / included))
    block = registry()[entry["block"]]
    state["transitions"] = {o: o if o in outcomes else "aborted" for o in block.all_outcomes() if o != "preempted"}
    return yaml.safe_dump({"format": 1, "name": name, "outcomes": outcomes, "start": name,
                           "states": {name: state}}, sort_keys=False)


def new_from_stub(file: Path, stub: str) -> Path:
    """A new behavior file (never over an existing one) from a stub of behaviors/stubs/: the stub's
    text with its name, description and includes changed, so its comments (and the line saying
    where your own steps go) stay."""
    known = sorted(p.stem for p in STUBS_DIR.glob("*.yaml"))
    source = STUBS_DIR / f"{stub}.yaml"
    if not NAME.match(stub) or not os.path.lexists(source):
        raise UserError(f"no stub '{stub}'; stubs: {', '.join(known)} (nothing was written)")
    try:
        confine.resolve_inside(source, [STUBS_DIR], "stubs may be in", remedy=LINK_OUT)
    except confine.OutsideRoots as err:
        raise err.at(f"stub '{stub}'") from None
    if os.path.lexists(file):
        raise UserError(f"{file} exists already: choose another name (nothing was written)")
    load_behavior(source)   # its own includes checked like any behavior's: bounded, UTF-8 YAML
    text = source.read_text(encoding="utf-8")
    # The stub's includes are relative to the stubs folder: keep them pointing there.
    target = file.resolve().parent
    edits = {"name": file.stem, "description": f"started from the {stub} stub"}
    spans = {}   # by where the value starts: an alias repeats its anchor's node, to be edited once
    for key, node in _scalars_to_edit(yaml.compose(text, Loader=yaml.SafeLoader)):
        value = edits[key] if key in edits else os.path.relpath((STUBS_DIR / node.value).resolve(), target)
        spans[node.start_mark.index] = (node.end_mark.index, yaml_text(value))
    for begin, (end, value) in sorted(spans.items(), reverse=True):   # the last first: earlier offsets stay put
        text = text[:begin] + value + text[end:]
    write_file_atomically(file, text.encode())
    return file


def _scalars_to_edit(root: yaml.Node) -> Iterator[tuple[str, yaml.ScalarNode]]:
    """In a behavior's composed YAML, ("name" | "description", value) and ("file", value) of every
    state_machine's include, at any depth: the values to change in a copy of it. The composer's
    marks are offsets in the text (the pure-Python composer: characters, not bytes)."""
    def get(node: yaml.Node | None, key: str) -> yaml.Node | None:
        if isinstance(node, yaml.MappingNode):
            return next((v for k, v in node.value if isinstance(k, yaml.ScalarNode) and k.value == key), None)
        return None

    def states(machine: yaml.Node | None) -> Iterator[tuple[str, yaml.ScalarNode]]:
        mapping = get(machine, "states")
        for _, state in mapping.value if isinstance(mapping, yaml.MappingNode) else ():
            block, include = get(state, "block"), get(get(state, "params"), "file")
            if getattr(block, "value", None) == "state_machine" and isinstance(include, yaml.ScalarNode):
                yield "file", include
            yield from states(get(state, "machine"))

    for key in ("name", "description"):
        if isinstance(get(root, key), yaml.ScalarNode):
            yield key, get(root, key)
    yield from states(root)


def _includes(spec: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """The `params` of every state_machine in a state or behavior spec, at any depth."""
    params = spec.get("params")
    if spec.get("block") == "state_machine" and isinstance(params, dict) and isinstance(params.get("file"), str):
        yield params
    for holder in (spec, spec.get("machine")):
        states = holder.get("states") if isinstance(holder, dict) else None
        for state in states.values() if isinstance(states, dict) else ():
            if isinstance(state, dict):
                yield from _includes(state)


def _map_includes(spec: dict[str, Any], change: Callable[[str], str]) -> None:
    """Rewrites `params.file` of every state_machine in a state or behavior spec, at any depth."""
    for params in _includes(spec):
        params["file"] = change(params["file"])


def _plain(value: Any) -> Any:
    """Data without the loader's line bookkeeping, for yaml.safe_dump."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    lib = subparsers.add_parser("library", help="the states library: saved nodes to reuse or run")
    sub = lib.add_subparsers(dest="library_command", metavar="COMMAND", required=True)
    add = sub.add_parser("add", help="save a node of a behavior under a name")
    add.add_argument("name")
    add.add_argument("--from", dest="file", type=Path, required=True, help="the behavior file")
    add.add_argument("--node", required=True, help="the node's path in it, e.g. grasp or situate/refine")
    add.add_argument("--force", action="store_true", help="replace an entry of that name")
    add.set_defaults(func=lambda a: print(f"saved {add_from_behavior(a.name, a.file, a.node, a.force)}"))
    sub.add_parser("list", help="the saved nodes").set_defaults(func=_list)
    show_cmd = sub.add_parser("show", help="a saved node, and the outcomes to wire when a behavior runs it")
    show_cmd.add_argument("name")
    show_cmd.set_defaults(func=lambda a: print(show(a.name), end=""))
    remove = sub.add_parser("remove", help="delete a saved node")
    remove.add_argument("name")
    remove.set_defaults(func=_remove)
    run = sub.add_parser("run", help="run a saved node directly on the executive")
    run.add_argument("name")
    run.set_defaults(func=_run)
    new = subparsers.add_parser("new", help="start a new behavior file from a stub")
    new.add_argument("file", type=Path)
    new.add_argument("--from", dest="stub", default="situate", help="the stub (default: situate)")
    new.set_defaults(func=_new)


def _new(args: argparse.Namespace) -> int:
    path = new_from_stub(args.file, args.stub)
    print(f"wrote {path}")
    try:
        confine.runnable(path)
    except confine.OutsideRoots as err:
        print(f"note: to run it, {err.reason}", file=sys.stderr)
    return 0


def _list(_args: argparse.Namespace) -> int:
    bad = 0
    for name, path in entries().items():
        try:
            entry = _read_entry(name, path)
        except UserError as err:
            bad += 1
            print(err, file=sys.stderr)
            continue
        print(f"{name:<24} {entry['block']:<18} {entry.get('from', '')}")
    return 2 if bad else 0


def _remove(args: argparse.Namespace) -> int:
    path = _entry_path(args.name)
    if not os.path.lexists(path):
        raise _missing(args.name)
    path.unlink()   # a link is removed itself, never what it points to
    print(f"removed '{args.name}'")
    return 0


def _run(args: argparse.Namespace) -> int:
    from executive.cli import run_behavior

    path = _in_library(".runs", f"{_check_name(args.name)}.yaml")
    write_file_atomically(path, as_behavior(args.name).encode())
    try:
        load_behavior(path)
    except BehaviorError as err:
        path.unlink()
        raise UserError(f"library entry '{args.name}' is no longer valid:\n{err}") from None
    return run_behavior(argparse.Namespace(file=path, node=None, step=False, launch=None, deployment=None,
                                           home="default", rtf=None))
