"""Behaviors as files: load (safe YAML only), validate before any run, and describe.

A behavior is a hierarchical state machine: a name, a start state, its outcomes, states
(block + parameters + transitions from each outcome to a state or an outcome of the
machine), nested machines (inline under a container block, or a saved behavior through the
`state_machine` block), and nodes of the states library (`library: NAME` in place of the block
and its parameters: the saved entry, checked where it is saved, wired by the behavior).
`preempted` needs no wiring: it always propagates up. Cycles are allowed (retries).

A file is user input, checked completely before anything runs, every problem one line
`FILE:LINE: state 'PATH': field 'FIELD': what is wrong; what to do`:

1. reading: rosco.yamlfile refuses duplicate keys (said here with the state and field they
   are in), text that is not UTF-8, binary, empty and non-mapping files, and documents hostile
   to the parser (too large, too deep, alias bombs);
2. structure: the models of executive.schema (made from the blocks' Param declarations:
   types, units, ranges, the URDF's joint limits, finite numbers), through rosco.schema, one
   state at a time by its block's model so that each problem names the state by its path in
   the hierarchy;
3. meaning: every outcome wired to a state or an outcome that exists, every state reachable,
   frames known, nested files and library entries loadable.

Items of lists are counted from 1, as people count: `key_frames[1]` is "key frame 1".
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from executive import confine
from executive.blocks import BASE_OUTCOMES, Block, registry
from executive.params import as_written, did_you_mean
from executive.schema import DEFAULT_OUTCOMES, FORMAT, ONE_LEVEL, LibraryState, models, product_blocks, state_model
from pr2_description import link_names
from rosco.errors import UserError
from rosco.schema import SchemaError, StrictModel, validate
from rosco.yamlfile import LineDict, load, yaml_problem

EXPECT = "a behavior: a mapping with format, name, start, outcomes and states"
ENTRY = "a library entry: a mapping with block and params"
ENTRY_ONLY = ("format", "name", "from")   # an entry's own fields, beside the node it saves
ALWAYS_KNOWN_FRAMES = {"map", "odom", "base_footprint", "task_frame"}
RUNTIME_FRAME = re.compile(r"^(tag_\d+|task_[A-Za-z0-9_]+|face(_[A-Za-z0-9_]+)?)$")
_DUPLICATE = re.compile(r":(\d+): key .* appears twice in the same mapping \(lines (\d+) and \d+\)")
_MERGE_TAG = "tag:yaml.org,2002:merge"


@dataclass
class State:
    name: str
    block: type[Block]
    params: dict[str, Any]          # SI values, defaults filled in
    transitions: dict[str, str]     # outcome -> state name or machine outcome
    line: int
    child: "Machine | None" = None  # containers and state_machine
    outcomes: tuple[str, ...] = ()
    library: str = ""               # the library entry the node runs (`library: NAME`), if any


@dataclass
class Machine:
    start: str
    outcomes: tuple[str, ...]
    states: dict[str, State]
    source: Path
    line: int


@dataclass
class Behavior:
    name: str
    description: str
    machine: Machine
    path: Path

    def walk(self) -> list[tuple[str, State]]:
        """(path, state) of every node, depth first."""
        out: list[tuple[str, State]] = []

        def visit(machine: Machine, prefix: str) -> None:
            for name, state in machine.states.items():
                path = f"{prefix}/{name}" if prefix else name
                out.append((path, state))
                if state.child is not None:
                    visit(state.child, path)
        visit(self.machine, "")
        return out


class BehaviorError(UserError):
    """Everything wrong with a behavior file, one problem a line."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        super().__init__("\n".join(problems))


@dataclass
class _Checker:
    path: Path
    known_frames: set[str]
    problems: list[str] = field(default_factory=list)
    loading: tuple[Path, ...] = ()
    unwired: set[str] = field(default_factory=set)   # states whose outcomes or transitions are not known
    entries: dict[str, tuple[Path, Any] | str] = field(default_factory=dict)   # read once: (file, data) or why not

    def problem(self, line: int, message: str, state: str | None = None, fld: str | None = None) -> None:
        where = f"{self.path}:{line}:" if line else f"{self.path}:"
        who = f" state '{state}':" if state else ""
        what = f" field '{fld}':" if fld else ""
        self.problems.append(f"{where}{who}{what} {message}")

    def structure(self, model: type[StrictModel], data: Any, where: str | None) -> Any:
        """`data` validated by `model`, a machine's states left as written (checked one by one);
        None when it has problems, which are added."""
        place = (lambda loc: None if loc else f"state '{where}'") if where else None
        try:
            return validate(model, data, self.path, context={ONE_LEVEL: True}, place=place)
        except SchemaError as err:
            self.problems.extend(err.problems)
            return None

    def machine(self, data: Any, prefix: str) -> Machine | None:
        """The machine `data` holds (its own fields validated already), its states checked."""
        states_data = data.get("states") if isinstance(data, dict) else None
        if not isinstance(states_data, dict):
            return None
        states: dict[str, State] = {}
        for name, spec in states_data.items():
            if isinstance(name, str):   # other keys: the model said so
                state = self.state(_join(prefix, name), spec, _line(states_data, name))
                if state is not None:
                    states[name] = state
        start = data.get("start")
        if isinstance(start, str) and start not in states_data:
            self.problem(_line(data, "start"), f"the start state '{start}' does not exist"
                         f"{did_you_mean(start, states_data)}", state=_where(prefix) if prefix else None,
                         fld="machine.start" if prefix else "start")
        machine = Machine(start if isinstance(start, str) else "", _outcomes(data), states, self.path, data.line)
        self._wiring(machine, states_data, prefix)
        return machine

    def state(self, path: str, spec: Any, line: int) -> State | None:
        where = _where(path)
        if not isinstance(spec, dict):
            self.problem(line, "must be a mapping with 'block', 'params' and 'transitions'", state=where)
            return None
        if "library" in spec:
            return self.library_node(path, spec, line)
        block = registry().get(spec.get("block")) if isinstance(spec.get("block"), str) else None
        if block is None:
            self.unknown_block(where, spec, line)
            return None
        checked = self.structure(state_model(block), spec, where)
        self.frames(where, block, spec.get("params"), line)
        name = path.rsplit("/", 1)[-1]
        child, outcomes = None, block.all_outcomes()
        if block.name == "state_machine":
            child = self.include(path, checked.params.file, _line(spec.get("params"), "file") or line) \
                if checked is not None else None
            if child is not None:
                outcomes = child.outcomes
        elif block.container and isinstance(spec.get("machine"), dict):
            child = self.machine(spec["machine"], path)
            if child is not None and not block.runs_child:
                outcomes = tuple(dict.fromkeys([*child.outcomes, *block.all_outcomes()]))
        if child is None and (block.name == "state_machine" or block.container) or \
                not isinstance(spec.get("transitions", {}), dict):
            self.unwired.add(path)
        if checked is None:
            return State(name, block, {}, _transitions_as_written(spec), line, child, outcomes)
        params = {p.name: p.to_si(getattr(checked.params, p.name)) for p in block.params}
        return State(name, block, params, dict(checked.transitions), line, child, outcomes)

    def library_node(self, path: str, spec: dict, line: int) -> State | None:
        """A `library: NAME` node: the entry's block, parameters and child machine, checked in the
        entry's file; its outcomes wired by this machine's `transitions`."""
        where, name_line = _where(path), _line(spec, "library") or line
        for other in ("block", "params", "machine"):
            if other in spec:
                self.problem(_line(spec, other), "a library node runs its entry as saved: give 'library' and "
                             "'transitions' only; to change it, copy the entry (`rosco library show NAME`) into "
                             "this file as a block node", state=where, fld=other)
                return None
        checked = self.structure(LibraryState, spec, where)
        node = self.saved(path, checked.library, name_line) if checked is not None else None
        return None if node is None else replace(node, transitions=dict(checked.transitions), line=line)

    def saved(self, path: str, name: str, line: int) -> State | None:
        """The node library entry `name` saves, checked in the entry's file as node `path` of this
        machine (the frames this behavior makes are known there); None when it has problems."""
        where = _where(path)
        found = self.entry(name)
        if isinstance(found, str):
            self.problem(line, found, state=where, fld="library")
            return None
        file, data = found
        if file in (*self.loading, self.path.resolve()):
            self.problem(line, f"library entry '{name}' includes itself (through "
                         f"{' -> '.join(p.name for p in (*self.loading, self.path))})", state=where, fld="library")
            return None
        checker = _Checker(file, set(), loading=(*self.loading, self.path.resolve()))
        checker.known_frames = self.known_frames | checker.made_frames(data.get("machine"))
        node = checker.state(path, _node_of(data), data.line)
        if "transitions" in data:
            checker.problem(_line(data, "transitions"), "a library entry has no transitions: each behavior that "
                            "runs it says where its outcomes go; remove them", fld="transitions")
        self.problems.extend(checker.problems)
        self.unwired |= checker.unwired
        return None if node is None or checker.problems else replace(node, library=name)

    def entry(self, name: str) -> tuple[Path, Any] | str:
        """The file and data of library entry `name`, or what is wrong (read once per file checked)."""
        if name not in self.entries:
            try:
                file = confine.library_entry(name)
                if not file.is_file():
                    found: tuple[Path, Any] | str = (f"no library entry '{name}'"
                                                     f"{did_you_mean(name, confine.library_entries())} "
                                                     "(`rosco library list` shows the entries)")
                else:
                    found = (file, load(file, expect=ENTRY))
            except confine.OutsideRoots as err:
                found = f"library entry '{name}': {err.reason}"
            except yaml.YAMLError as err:   # rosco.yamlfile's YamlFileError: the entry's file and line named
                found = f"library entry '{name}' cannot be read: {yaml_problem(file, err)}"
            self.entries[name] = found
        return self.entries[name]

    def made_frames(self, data: Any) -> set[str]:
        """The frames the states of a machine (or file) will make: named after nodes whose block
        (or library entry's block) makes one."""
        made = set()
        for name, spec in _all_states(data):
            if not isinstance(spec, dict):
                continue
            block = spec.get("block")
            if isinstance(spec.get("library"), str) and confine.ENTRY_NAME.match(spec["library"]):
                found = self.entry(spec["library"])
                block = found[1].get("block") if isinstance(found, tuple) else None
            if isinstance(block, str) and getattr(registry().get(block), "makes_frame", False):
                made.add(str(name))
        return made

    def unknown_block(self, where: str, spec: dict, line: int) -> None:
        given = spec.get("block")
        if "block" not in spec:
            self.problem(line, "no 'block': name the block this state runs; see `rosco blocks` for the list",
                         state=where, fld="block")
        elif isinstance(given, str):
            hint = did_you_mean(given, product_blocks()) or "; see `rosco blocks` for the list"
            self.problem(_line(spec, "block"), f"unknown block '{given}'{hint}", state=where, fld="block")
        else:
            self.problem(_line(spec, "block"), f"must name a block, got {as_written(given)}; see `rosco blocks` for "
                         "the list", state=where, fld="block")

    def frames(self, where: str, block: type[Block], params: Any, line: int) -> None:
        """Every frame parameter (given or default) names a frame that exists or will."""
        given = params if isinstance(params, dict) else {}
        for param in block.params:
            value = given.get(param.name, None if param.required else param.default)
            if param.kind == "frame" and isinstance(value, str) and value.strip() and not self.frame_known(value):
                self.problem(_line(given, param.name) or line, f"unknown frame '{value}'"
                             f"{did_you_mean(value, self.known_frames)}; frames are robot links, map, odom, "
                             "task_frame, tag_<id>, or a frame made by an earlier node", state=where,
                             fld=f"params.{param.name}")

    def frame_known(self, frame: str) -> bool:
        return frame in self.known_frames or bool(RUNTIME_FRAME.match(frame))

    def include(self, state: str, file: str, line: int) -> Machine | None:
        """The machine of a nested behavior file; one inside the allowed folders only (executive.confine)."""
        where = confine.state_path(state)
        try:
            path = confine.reference(self.path.parent / file, self.loading[0] if self.loading else self.path, file)
        except confine.OutsideRoots as err:
            self.problem(line, err.reason, state=where, fld="params.file")
            return None
        if path in self.loading:
            self.problem(line, f"'{file}' includes itself (through {' -> '.join(p.name for p in self.loading)})",
                         state=where, fld="params.file")
            return None
        if not path.is_file():
            self.problem(line, f"no behavior file '{file}' (looked for {path})", state=where, fld="params.file")
            return None
        try:
            with confine.nested_in(where):
                included = load_behavior(path, self.loading + (self.path.resolve(),))
        except BehaviorError as err:
            self.problems.extend(err.problems)
            return None
        return included.machine

    def _wiring(self, machine: Machine, states_data: dict, prefix: str) -> None:
        """Every outcome connected to something that exists; every state reachable."""
        for name, state in machine.states.items():
            path, spec = _join(prefix, name), states_data[name]
            where = _where(path)
            transitions = spec.get("transitions")
            known = path not in self.unwired
            for outcome, target in state.transitions.items():
                tline = _line(transitions, outcome) or state.line
                if known and outcome not in state.outcomes:
                    what = f"library entry '{state.library}'" if state.library else state.block.name
                    self.problem(tline, f"{what} has no outcome '{outcome}'"
                                 f"{did_you_mean(outcome, state.outcomes)}; its outcomes: {', '.join(state.outcomes)}",
                                 state=where, fld=f"transitions.{outcome}")
                elif target not in states_data and target not in machine.outcomes:
                    self.problem(tline, f"outcome '{outcome}' goes to '{target}', which is neither a state nor an "
                                 f"outcome of this machine{did_you_mean(target, [*machine.states, *machine.outcomes])}",
                                 state=where, fld=f"transitions.{outcome}")
            for outcome in state.outcomes if known else ():
                if outcome != "preempted" and outcome not in state.transitions:
                    self.problem(state.line, f"outcome '{outcome}' is not connected: say where it goes "
                                 f"(a state, or one of {', '.join(machine.outcomes)})", state=where,
                                 fld=f"transitions.{outcome}")
        if machine.start in machine.states and not any(_join(prefix, n) in self.unwired for n in machine.states) \
                and len(machine.states) == len(states_data):   # else what a state leads to is not known
            reached, todo = set(), [machine.start]
            while todo:
                current = todo.pop()
                if current in reached or current not in machine.states:
                    continue
                reached.add(current)
                todo.extend(machine.states[current].transitions.values())
            for name, state in machine.states.items():
                if name not in reached:
                    self.problem(state.line, f"unreachable: no transition leads here from the start "
                                 f"state '{machine.start}'", state=_where(_join(prefix, name)))


def _join(prefix: str, name: str) -> str:
    return f"{prefix}/{name}" if prefix else name


def _where(path: str) -> str:
    """A state's path in the hierarchy, from the top-level file (through the files including this one)."""
    return confine.state_path(path)


def _line(mapping: Any, key: Any) -> int:
    return getattr(mapping, "key_lines", {}).get(key, 0)


def _outcomes(data: Any) -> tuple[str, ...]:
    """A machine's outcomes as written (the model reported any that are not names), and preempted."""
    raw = data.get("outcomes", DEFAULT_OUTCOMES)
    names = raw if isinstance(raw, list) and all(isinstance(o, str) and o for o in raw) else DEFAULT_OUTCOMES
    return tuple(dict.fromkeys([*names, "preempted"]))


def _node_of(entry: LineDict) -> LineDict:
    """The node a library entry saves (block, params, machine), with the entry file's lines."""
    node = LineDict({k: v for k, v in entry.items() if k not in ENTRY_ONLY and k != "transitions"})
    node.line, node.key_lines = entry.line, entry.key_lines
    return node


def _transitions_as_written(spec: dict) -> dict[str, str]:
    """The wiring of a state with problems, for the checks of the machine around it."""
    raw = spec.get("transitions")
    return {k: v for k, v in raw.items() if isinstance(k, str) and isinstance(v, str)} if isinstance(raw, dict) else {}


def robot_frames() -> frozenset[str]:
    """The robot's link names, from the description every process uses."""
    return link_names()


def load_behavior(path: str | Path, loading: tuple[Path, ...] = ()) -> Behavior:
    """Loads and validates; BehaviorError lists every problem found."""
    path = Path(path)
    try:
        data = load(path, expect=EXPECT)
    except yaml.YAMLError as err:   # rosco.yamlfile's YamlFileError: one line, file and line named
        raise BehaviorError([_duplicate_in_words(path, str(err)) or yaml_problem(path, err)]) from None
    checker = _Checker(path, set(), loading=loading)
    checker.known_frames = ALWAYS_KNOWN_FRAMES | robot_frames() | checker.made_frames(data)
    checker.structure(models(), data, None)
    machine = checker.machine(data, "")
    if checker.problems or machine is None:
        raise BehaviorError(checker.problems or [f"{path}: the behavior has no states"])
    return Behavior(data["name"], data.get("description", ""), machine, path)


def entry_node(name: str) -> State:
    """The node library entry `name` saves, checked on its own (BehaviorError lists its problems):
    its block, parameters, child machine and outcomes."""
    models()   # completes the containers' state models (their child Machine)
    checker = _Checker(confine.library_dir(), ALWAYS_KNOWN_FRAMES | robot_frames())
    node = checker.saved(name, name, 0)
    if node is None:
        raise BehaviorError(checker.problems)
    return node


def _all_states(data: Any) -> list[tuple[Any, Any]]:
    out = []
    states = data.get("states") if isinstance(data, dict) else None
    if isinstance(states, dict):
        for name, spec in states.items():
            out.append((name, spec))
            if isinstance(spec, dict) and isinstance(spec.get("machine"), dict):
                out.extend(_all_states(spec["machine"]))
    return out


def _duplicate_in_words(path: Path, refusal: str) -> str | None:
    """rosco.yamlfile's refusal of a key given twice, with the state and the field it is in.

    The file passed the reader's size, depth and alias checks before its keys were built, so
    composing it again (nodes only, nothing constructed) is safe."""
    found = _DUPLICATE.search(refusal)
    if found is None:
        return None
    line, first = int(found[1]), int(found[2])
    try:
        root = yaml.compose(path.read_text(encoding="utf-8"), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except (OSError, UnicodeError, yaml.YAMLError):   # changed meanwhile: the reader's words will do
        return None
    loc = _key_at(root, line)
    if loc is None:
        return None
    state, fld = _split_state(loc)
    where = f"{path}:{line}:" + (f" state '{_where('/'.join(state))}':" if state else "")
    if not fld:
        return f"{where} two states of one machine have this name (lines {first} and {line}); rename one"
    return f"{where} field '{_field_path(fld)}': given twice (lines {first} and {line}); keep only one"


def _field_path(loc: list[Any]) -> str:
    """['params', 'key_frames', 0, 'time'] -> 'params.key_frames[1].time' (items counted from 1)."""
    text = ""
    for part in loc:
        text += f"[{part + 1}]" if isinstance(part, int) else f".{part}" if text else str(part)
    return text


def _split_state(loc: tuple[Any, ...]) -> tuple[list[str], list[Any]]:
    """('states', 'a', 'machine', 'states', 'b', 'params', 'x') -> (['a', 'b'], ['params', 'x'])."""
    state, rest, head = [], list(loc), ["states"]
    while rest[:len(head)] == head and len(rest) > len(head):
        state.append(str(rest[len(head)]))
        rest, head = rest[len(head) + 1:], ["machine", "states"]
    return state, rest


def _key_at(root: yaml.Node | None, line: int) -> tuple[Any, ...] | None:
    """The path of keys to the key on `line` that repeats an earlier key of its mapping."""
    todo: list[tuple[Any, tuple[Any, ...]]] = [(root, ())]
    while todo:
        node, loc = todo.pop()
        if isinstance(node, yaml.MappingNode):
            seen: set[str] = set()
            for key, value in node.value:
                if not isinstance(key, yaml.ScalarNode) or key.tag == _MERGE_TAG:
                    continue
                if key.value in seen and key.start_mark.line + 1 == line:
                    return (*loc, key.value)
                seen.add(key.value)
                todo.append((value, (*loc, key.value)))
        elif isinstance(node, yaml.SequenceNode):
            todo.extend((item, (*loc, index)) for index, item in enumerate(node.value))
    return None


__all__ = ["BASE_OUTCOMES", "ENTRY", "FORMAT", "Behavior", "BehaviorError", "Machine", "State", "entry_node",
           "load_behavior"]
