"""Behaviors as files: load (safe YAML only), validate before any run, and describe.

A behavior is a hierarchical state machine: a name, a start state, its outcomes, states
(block + parameters + transitions from each outcome to a state or an outcome of the
machine), nested machines (inline under a container block, or a saved behavior through the
`state_machine` block). `preempted` needs no wiring: it always propagates up. Validation
names the file, the line, the state and the field of every problem, in words a person can
act on; cycles are allowed (retries).
"""
from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from executive.blocks import BASE_OUTCOMES, Block, registry
from executive.params import ParamError
from pr2_description import link_names
from rosco.errors import UserError
from rosco.yamlfile import LineDict, load, yaml_problem

FORMAT = 1
TOP_KEYS = ("format", "name", "description", "start", "outcomes", "states")
MACHINE_KEYS = ("start", "outcomes", "states")
STATE_KEYS = ("block", "params", "transitions", "machine", "description")
ALWAYS_KNOWN_FRAMES = {"map", "odom", "base_footprint", "task_frame"}
RUNTIME_FRAME = re.compile(r"^(tag_\d+|task_[A-Za-z0-9_]+|face(_[A-Za-z0-9_]+)?)$")


@dataclass
class State:
    name: str
    block: type[Block]
    params: dict[str, Any]          # SI values, defaults filled in
    transitions: dict[str, str]     # outcome -> state name or machine outcome
    line: int
    child: "Machine | None" = None  # containers and state_machine
    outcomes: tuple[str, ...] = ()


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

    def problem(self, line: int, message: str, state: str | None = None, fld: str | None = None) -> None:
        where = f"{self.path}:{line}:" if line else f"{self.path}:"
        who = f" state '{state}':" if state else ""
        what = f" field '{fld}':" if fld else ""
        self.problems.append(f"{where}{who}{what} {message}")

    def machine(self, data: LineDict, where: str) -> Machine | None:
        if not isinstance(data, dict):
            self.problem(getattr(data, "line", 0), f"{where} must be a mapping with start, outcomes and states")
            return None
        outcomes = self._outcomes(data)
        states_data = data.get("states")
        if not isinstance(states_data, dict) or not states_data:
            self.problem(_line(data, "states"), "'states' must map state names to their block and settings",
                         fld="states")
            return None
        states: dict[str, State] = {}
        for name, spec in states_data.items():
            state = self.state(str(name), spec, _line(states_data, name))
            if state is not None:
                states[str(name)] = state
        start = data.get("start")
        if start is None:
            self.problem(data.line, "no 'start': name the state the machine begins in", fld="start")
        elif not isinstance(start, str):
            self.problem(_line(data, "start"), "'start' must be the name of a state", fld="start")
        elif start not in states_data:
            self.problem(_line(data, "start"), f"the start state '{start}' does not exist{_did_you_mean(start, states_data)}",
                         fld="start")
        machine = Machine(str(start), outcomes, states, self.path, data.line)
        self._wiring(machine, states_data)
        return machine

    def _outcomes(self, data: LineDict) -> tuple[str, ...]:
        raw = data.get("outcomes", ["succeeded", "aborted"])
        if not isinstance(raw, list) or not all(isinstance(o, str) and o for o in raw):
            self.problem(_line(data, "outcomes"), "'outcomes' must be a list of names, e.g. [succeeded, aborted]",
                         fld="outcomes")
            raw = ["succeeded", "aborted"]
        return tuple(dict.fromkeys([*raw, "preempted"]))

    def state(self, name: str, spec: Any, line: int) -> State | None:
        if not isinstance(spec, dict):
            self.problem(line, "must be a mapping with 'block', 'params' and 'transitions'", state=name)
            return None
        for key in spec:
            if key not in STATE_KEYS:
                self.problem(_line(spec, key), f"unknown field '{key}'{_did_you_mean(key, STATE_KEYS)}",
                             state=name, fld=str(key))
        blocks = registry()
        block_name = spec.get("block")
        if not isinstance(block_name, str) or block_name not in blocks:
            hint = _did_you_mean(str(block_name), blocks) or "; see `rosco blocks` for the list"
            self.problem(_line(spec, "block"), f"unknown block '{block_name}'{hint}", state=name, fld="block")
            return None
        block = blocks[block_name]
        params = self.params(name, block, spec.get("params") or {}, _line(spec, "params") or line)
        child, outcomes = None, block.all_outcomes()
        if block.name == "state_machine" and params.get("file"):
            child = self.include(name, params["file"], _line(spec, "params") or line)
            if child is not None:
                outcomes = child.outcomes
        elif block.container:
            if "machine" not in spec:
                self.problem(line, f"a {block.name} holds a child machine: add 'machine:' with start, "
                                   "outcomes and states", state=name, fld="machine")
            else:
                child = self.machine(spec["machine"], f"state '{name}': the machine")
                if child is not None:
                    outcomes = tuple(dict.fromkeys([*child.outcomes, *block.all_outcomes()]))
        elif "machine" in spec:
            self.problem(_line(spec, "machine"), f"a {block.name} holds no child machine; only containers do",
                         state=name, fld="machine")
        transitions = spec.get("transitions") or {}
        if not isinstance(transitions, dict):
            self.problem(_line(spec, "transitions"), "must map each outcome to a state or an outcome",
                         state=name, fld="transitions")
            transitions = {}
        return State(name, block, params, {str(k): str(v) for k, v in transitions.items()}, line, child, outcomes)

    def params(self, state: str, block: type[Block], raw: Any, line: int) -> dict[str, Any]:
        if not isinstance(raw, dict):
            self.problem(line, "must be a mapping of parameter names to values", state=state, fld="params")
            return {}
        declared = {p.name: p for p in block.params}
        out: dict[str, Any] = {}
        for key, value in raw.items():
            if key not in declared:
                self.problem(_line(raw, key), f"{block.name} has no parameter '{key}'"
                             f"{_did_you_mean(str(key), declared) or '; its parameters: ' + ', '.join(declared)}",
                             state=state, fld=f"params.{key}")
        for pname, param in declared.items():
            try:
                if pname in raw:
                    out[pname] = param.convert(raw[pname])
                elif param.required:
                    self.problem(line, f"{block.name} needs '{pname}' ({param.doc})", state=state,
                                 fld=f"params.{pname}")
                else:
                    out[pname] = param.default_si()
            except ParamError as err:
                self.problem(_line(raw, pname) or line, str(err), state=state, fld=f"params.{pname}")
                continue
            if param.kind == "frame" and pname in out and not self.frame_known(out[pname]):
                self.problem(_line(raw, pname) or line, f"unknown frame '{out[pname]}'"
                             f"{_did_you_mean(out[pname], self.known_frames)}; frames are robot links, map, odom, "
                             "task_frame, tag_<id>, or a frame made by an earlier node", state=state,
                             fld=f"params.{pname}")
        return out

    def frame_known(self, frame: str) -> bool:
        return frame in self.known_frames or bool(RUNTIME_FRAME.match(frame))

    def include(self, state: str, file: str, line: int) -> Machine | None:
        path = (self.path.parent / file).resolve()
        if path in self.loading:
            self.problem(line, f"'{file}' includes itself (through {' -> '.join(p.name for p in self.loading)})",
                         state=state, fld="params.file")
            return None
        if not path.is_file():
            self.problem(line, f"no behavior file '{file}' (looked for {path})", state=state, fld="params.file")
            return None
        try:
            included = load_behavior(path, self.loading + (self.path.resolve(),))
        except BehaviorError as err:
            self.problems.extend(err.problems)
            return None
        return included.machine

    def _wiring(self, machine: Machine, states_data: LineDict) -> None:
        """Every outcome connected to something that exists; every state reachable."""
        for name, state in machine.states.items():
            spec = states_data[name]
            for outcome, target in state.transitions.items():
                tline = _line(spec.get("transitions"), outcome) if isinstance(spec.get("transitions"), dict) else 0
                if outcome not in state.outcomes:
                    self.problem(tline, f"{state.block.name} has no outcome '{outcome}'"
                                 f"{_did_you_mean(outcome, state.outcomes)}; its outcomes: {', '.join(state.outcomes)}",
                                 state=name, fld=f"transitions.{outcome}")
                elif target not in states_data and target not in machine.outcomes:
                    self.problem(tline, f"outcome '{outcome}' goes to '{target}', which is neither a state nor an "
                                 f"outcome of this machine{_did_you_mean(target, [*machine.states, *machine.outcomes])}",
                                 state=name, fld=f"transitions.{outcome}")
            for outcome in state.outcomes:
                if outcome != "preempted" and outcome not in state.transitions:
                    self.problem(state.line, f"outcome '{outcome}' is not connected: say where it goes "
                                 f"(a state, or one of {', '.join(machine.outcomes)})", state=name,
                                 fld=f"transitions.{outcome}")
        if machine.start in machine.states:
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
                                 f"state '{machine.start}'", state=name)


def _line(mapping: Any, key: Any) -> int:
    return getattr(mapping, "key_lines", {}).get(key, 0)


def _did_you_mean(word: str, options: Any) -> str:
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def robot_frames() -> frozenset[str]:
    """The robot's link names, from the description every process uses."""
    return link_names()


def load_behavior(path: str | Path, loading: tuple[Path, ...] = ()) -> Behavior:
    """Loads and validates; BehaviorError lists every problem found."""
    path = Path(path)
    try:
        data = load(path)
    except OSError as err:
        raise BehaviorError([f"{path}: cannot read the behavior file: {err.strerror}"]) from None
    except yaml.YAMLError as err:
        raise BehaviorError([yaml_problem(path, err)]) from None
    if not isinstance(data, dict):
        raise BehaviorError([f"{path}: a behavior file is a mapping with format, name, start, outcomes and states"])
    blocks = registry()
    made = {str(n) for n, s in _all_states(data) if isinstance(s, dict) and isinstance(s.get("block"), str)
            and getattr(blocks.get(s["block"]), "makes_frame", False)}
    checker = _Checker(path, ALWAYS_KNOWN_FRAMES | robot_frames() | made, loading=loading)
    if data.get("format") != FORMAT:
        checker.problem(_line(data, "format") or data.line, f"'format' must be {FORMAT} (this executive reads format "
                        f"{FORMAT}), got {data.get('format')!r}", fld="format")
    for key in data:
        if key not in TOP_KEYS:
            checker.problem(_line(data, key), f"unknown field '{key}'{_did_you_mean(str(key), TOP_KEYS)}", fld=str(key))
    name = data.get("name")
    if not isinstance(name, str) or not name:
        checker.problem(data.line, "'name' must name the behavior", fld="name")
    machine = checker.machine(data, "the behavior")
    if checker.problems or machine is None:
        raise BehaviorError(checker.problems or [f"{path}: the behavior has no states"])
    return Behavior(str(name), str(data.get("description", "")), machine, path)


def _all_states(data: Any) -> list[tuple[Any, Any]]:
    out = []
    states = data.get("states") if isinstance(data, dict) else None
    if isinstance(states, dict):
        for name, spec in states.items():
            out.append((name, spec))
            if isinstance(spec, dict) and isinstance(spec.get("machine"), dict):
                out.extend(_all_states(spec["machine"]))
    return out


__all__ = ["BASE_OUTCOMES", "Behavior", "BehaviorError", "Machine", "State", "load_behavior"]
