"""Property: whatever a behavior file holds, loading it gives a Behavior or one clean error.

Hypothesis writes random behavior trees (blocks from the registry, parameters of the right and
of wrong types, random wiring, nested machines, includes) and random mutations of the shipped
behaviors (keys deleted, renamed, duplicated; values retyped, .nan, .inf, nested too deep).
Every outcome must be a Behavior, or a UserError (BehaviorError) listing non-empty problems of
one line each, each naming its file; any other exception fails. `make test` runs the CI
profile (a few seconds); `make test-long` runs many more examples.
"""
from __future__ import annotations

import copy
import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from executive.behavior import Behavior, load_behavior
from executive.blocks import Block
from executive.params import Param
from executive.schema import product_blocks
from rosco.errors import UserError

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted((REPO / "behaviors").glob("*.yaml"))
SHIPPED_DATA = [yaml.safe_load(path.read_text()) for path in SHIPPED]
BLOCKS = list(product_blocks().values())
NAMES = ["a", "b", "grasp", "open_drawer", "wait", "params", "block", "machine", "1"]
OUTCOMES = ["succeeded", "aborted", "done", "failed", "timed_out", "detected_event"]
FRAMES = ["map", "odom", "base_footprint", "task_frame", "r_gripper_tool_frame", "tag_7", "a", "nowhere", "", " "]
CHILDREN = ["child.yaml", "bad_child.yaml", "nowhere.yaml", "fuzz.yaml", "../outside.yaml", "/etc/hostname", ""]
CHILD = {"format": 1, "name": "child", "start": "x", "outcomes": ["done", "failed"],
         "states": {"x": {"block": "sleep", "params": {"seconds": 0.1},
                          "transitions": {"succeeded": "done", "aborted": "failed"}}}}

CI = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                      HealthCheck.too_slow])
LONG = settings(CI, max_examples=5000)

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.integers(),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                    st.sampled_from(["sleep", "succeeded", "deg", "1.5", "yes", "0x10", ".nan"]))
anything = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.one_of(st.text(max_size=6), st.sampled_from(NAMES)), inner,
                                                 max_size=4)), max_leaves=12)


def right_value(param: Param, inside: bool = False) -> st.SearchStrategy[Any]:
    """Values of the right type: inside the declared range, or (unless `inside`) just outside."""
    if param.kind in ("float", "int"):
        low = -1e3 if param.minimum is None else param.minimum
        high = 1e3 if param.maximum is None else param.maximum
        within = st.floats(low, high) if param.kind == "float" else st.integers(int(low), int(high))
        return within if inside else st.one_of(within, st.sampled_from([low - 1, high + 1, float("nan"),
                                                                          float("inf")]))
    if param.kind == "bool":
        return st.booleans()
    if param.kind == "choice":
        return st.sampled_from(param.choices if inside else [*param.choices, param.choices[0].upper()])
    if param.kind == "frame":
        return st.sampled_from(FRAMES[:6] if inside else FRAMES)
    if param.kind == "str":
        if param.name == "file":
            return st.just("child.yaml") if inside else st.sampled_from(CHILDREN)
        pattern = getattr(param, "pattern", "")   # a text with a rule of its own (speak's voice)
        return st.from_regex(pattern, fullmatch=True) if inside and pattern else st.text(max_size=12)
    if param.kind == "joints":
        if inside:
            limits = [Param(j, "float", j, unit=param.unit, joint=j) for j in param.joints]
            return st.tuples(*(right_value(p, inside) for p in limits)).map(list)
        return st.lists(st.floats(-250, 250), min_size=len(param.joints) - 1, max_size=len(param.joints) + 1)
    if isinstance(param.item, Param):
        return st.lists(right_value(param.item, inside), max_size=3)
    return st.lists(st.fixed_dictionaries({}, optional={f.name: value(f, inside) for f in param.item}), max_size=3)


def value(param: Param, inside: bool = False) -> st.SearchStrategy[Any]:
    return right_value(param, inside) if inside else st.one_of(right_value(param), right_value(param), scalars)


def params(block: type[Block], good: bool) -> st.SearchStrategy[dict[str, Any]]:
    required = {p.name: value(p, good) for p in block.params if p.required and good}
    optional = {p.name: value(p, good) for p in block.params if not (p.required and good)}
    return st.fixed_dictionaries(required, optional={**optional, **({} if good else {"bogus": scalars})})


@st.composite
def machine(draw: st.DrawFn, depth: int = 0, good: bool | None = None) -> dict[str, Any]:
    """A random machine: states of random blocks, containers holding machines, and parameters and
    wiring either right (each state's outcomes to the next state or an outcome) or at random."""
    good = draw(st.booleans()) if good is None else good
    names = draw(st.lists(st.sampled_from(NAMES), min_size=1, max_size=4, unique=True))
    outcomes = draw(st.lists(st.sampled_from(OUTCOMES[:4]), min_size=1, max_size=3, unique=True))
    states: dict[str, Any] = {}
    for index, name in enumerate(names):
        block = draw(st.sampled_from(BLOCKS))
        state: dict[str, Any] = {"block": block.name if good else draw(st.sampled_from([block.name, block.name[:-1]]))}
        if good or draw(st.booleans()):
            state["params"] = draw(params(block, good))
        ends = list(block.all_outcomes())
        if block.container and (good or draw(st.integers(0, 3)) > depth):
            state["machine"] = draw(machine(depth + 1, good))
            ends += state["machine"]["outcomes"]
        if block.name == "state_machine":
            ends = [*CHILD["outcomes"], "preempted"]
        targets = [*names[index + 1:], *outcomes] if good else [*names, *outcomes, "nowhere"]
        wiring = st.fixed_dictionaries({o: st.sampled_from(targets) for o in ends if o != "preempted"})
        state["transitions"] = draw(wiring if good else st.dictionaries(
            st.sampled_from([*ends, "bogus"]), st.sampled_from(targets), max_size=5))
        if not good and draw(st.integers(0, 9)) == 0:
            state[draw(st.sampled_from(["descripton", "machine", "description"]))] = draw(scalars)
        states[name] = state
    start = names[0] if good else draw(st.sampled_from([*names, "nowhere"]))
    return {"start": start, "outcomes": outcomes, "states": states}


random_behaviors = machine().map(lambda m: {"format": 1, "name": "random", **m})


def paths(node: Any, at: tuple = ()) -> list[tuple]:
    """Every key or index path in the data."""
    out = [at] if at else []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        out.extend(paths(child, (*at, key)))
    return out


@st.composite
def mutated_shipped(draw: st.DrawFn) -> str:
    """A shipped behavior with a few things broken, as YAML text."""
    doc = copy.deepcopy(draw(st.sampled_from(SHIPPED_DATA)))
    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.sampled_from(paths(doc)))
        parent = doc
        for key in where[:-1]:
            parent = parent[key]
        key, op = where[-1], draw(st.sampled_from(["delete", "retype", "rename", "nan", "inf", "deep", "copy"]))
        if op == "delete":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from([*NAMES, str(key)[:-1] or "x", 3]))] = parent.pop(key)
        elif op == "copy" and isinstance(parent, dict):
            parent[draw(st.sampled_from(NAMES))] = copy.deepcopy(parent[key])
        elif op == "deep":
            nested: list[Any] = []
            parent[key] = nested
            for _ in range(draw(st.integers(60, 70))):
                nested.append([])
                nested = nested[0]
        elif op in ("nan", "inf"):
            parent[key] = float("nan") if op == "nan" else draw(st.sampled_from([1, -1])) * float("inf")
        else:
            parent[key] = draw(anything)
    text = yaml.safe_dump(doc, sort_keys=False)
    lines = text.splitlines()
    if lines and draw(st.booleans()):   # a line given twice: duplicate keys, or worse
        at = draw(st.integers(0, len(lines) - 1))
        lines.insert(at, lines[at])
    return "\n".join(lines) + "\n"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A behavior's folder: a good and a bad child to include, and the stubs the shipped ones include."""
    (tmp_path / "child.yaml").write_text(yaml.safe_dump(CHILD))
    (tmp_path / "bad_child.yaml").write_text(yaml.safe_dump({**CHILD, "start": "y"}))
    shutil.copytree(REPO / "behaviors" / "stubs", tmp_path / "stubs")
    return tmp_path


def loads_cleanly(path: Path) -> str:
    """'valid' or 'refused'; anything else raises."""
    try:
        behavior = load_behavior(path)
    except UserError as err:
        problems = getattr(err, "problems", [str(err)])
        assert problems, "an error without a problem"
        for problem in problems:
            assert problem and "\n" not in problem, repr(problem)
            assert problem.split(":", 1)[0].endswith(".yaml"), problem   # names its file first
        return "refused"
    assert isinstance(behavior, Behavior) and behavior.walk()
    return "valid"


def check_random_tree(folder: Path, document: dict[str, Any]) -> None:
    path = folder / "fuzz.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    event(loads_cleanly(path))   # the share of valid trees shows in --hypothesis-show-statistics


def check_mutation(folder: Path, text: str) -> None:
    path = folder / "mutated.yaml"
    path.write_text(text)
    event(loads_cleanly(path))


@CI
@given(document=random_behaviors)
def test_a_random_behavior_tree_is_valid_or_one_clean_error(folder: Path, document: dict[str, Any]):
    check_random_tree(folder, document)


@CI
@given(text=mutated_shipped())
def test_a_mutated_shipped_behavior_is_valid_or_one_clean_error(folder: Path, text: str):
    check_mutation(folder, text)


@pytest.mark.long
@LONG
@given(document=random_behaviors)
def test_many_random_behavior_trees(folder: Path, document: dict[str, Any]):
    check_random_tree(folder, document)


@pytest.mark.long
@LONG
@given(text=mutated_shipped())
def test_many_mutated_shipped_behaviors(folder: Path, text: str):
    check_mutation(folder, text)


def test_the_shipped_behaviors_are_valid_in_a_folder_of_their_own(folder: Path):
    """The mutations start from valid files: unmutated, each loads."""
    for path in SHIPPED:
        (folder / path.name).write_text(path.read_text())
        assert loads_cleanly(folder / path.name) == "valid", path
