"""Behavior semantics with fast in-process blocks, validation of bad files, and a loader fuzz."""
from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Iterator

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from executive.behavior import BehaviorError, load_behavior
from executive.blocks import Block, BlockContext, register
from executive.engine import Executor, run_node
from executive.params import Param
from executive.services import Services
from rosco.bus import Bus

BAD = Path(__file__).parent / "data" / "behaviors" / "bad"


@register
class Outcome(Block):
    """Returns the outcome it is told to, after a delay (preemptible)."""

    name = "test_outcome"
    doc = "test block"
    outcomes = ("other", "timed_out")
    params = (Param("outcome", "str", "what to return", "succeeded"),
              Param("delay", "float", "how long to work", 0.0, unit="s"),
              Param("fail", "bool", "raise instead", False))

    def run(self, ctx: BlockContext, params: dict) -> str:
        if params["fail"]:
            raise RuntimeError("the test block broke")
        if not ctx.sleep(params["delay"]):
            return "preempted"
        return params["outcome"]


@register
class Event(Block):
    """A container whose watcher 'senses' an event after a delay, like gripper_event."""

    name = "test_event"
    doc = "test container"
    container = True
    outcomes = ("detected_event",)
    params = (Param("after", "float", "when the event happens", 0.1, unit="s"),)

    def run(self, ctx: BlockContext, params: dict) -> str:
        return "detected_event" if ctx.sleep(params["after"]) else "preempted"


@pytest.fixture
def services() -> Iterator[Services]:
    with Bus("engine-test") as bus:
        s = Services(bus)
        yield s
        s.close()


def behavior(tmp_path: Path, text: str, name: str = "b.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def run(path: Path, services: Services, **kwargs) -> Executor:
    ex = Executor(load_behavior(path), services, **kwargs)
    ex.run()
    return ex


def test_outcomes_route_to_the_states_they_name(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: routing
start: a
outcomes: [succeeded, aborted, other_end]
states:
  a: {block: test_outcome, params: {outcome: other}, transitions: {succeeded: aborted, other: b, aborted: aborted, timed_out: aborted}}
  b: {block: test_outcome, params: {outcome: timed_out}, transitions: {succeeded: aborted, other: aborted, aborted: aborted, timed_out: c}}
  c: {block: test_outcome, transitions: {succeeded: other_end, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    ex = run(path, services)
    assert ex.outcome == "other_end"
    assert [(n.path, n.outcome) for n in ex.nodes.values()] == [("a", "other"), ("b", "timed_out"), ("c", "succeeded")]


def test_nested_machines_map_their_outcomes_to_the_parent(tmp_path, services):
    behavior(tmp_path, """
format: 1
name: child
start: x
outcomes: [done, failed]
states:
  x: {block: test_outcome, params: {outcome: other}, transitions: {succeeded: done, other: failed, aborted: failed, timed_out: failed}}
""", "child.yaml")
    path = behavior(tmp_path, """
format: 1
name: parent
start: sub
states:
  sub: {block: state_machine, params: {file: child.yaml}, transitions: {done: aborted, failed: retry}}
  retry: {block: test_outcome, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    ex = run(path, services)
    assert ex.outcome == "succeeded"
    assert ex.nodes["sub"].outcome == "failed" and ex.nodes["sub/x"].outcome == "other"


def test_library_nodes_run_their_saved_block_and_machine(tmp_path, services):
    """Entries saved from one behavior, run by name in another: the saved parameters and child."""
    from executive import library

    source = behavior(tmp_path, """
format: 1
name: source
start: watch
states:
  watch:
    block: test_event
    params: {after: 60}
    transitions: {succeeded: odd, aborted: aborted, detected_event: aborted}
    machine:
      start: work
      outcomes: [succeeded, aborted]
      states:
        work: {block: test_outcome, params: {outcome: aborted}, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
  odd: {block: test_outcome, params: {outcome: other}, transitions: {succeeded: succeeded, other: succeeded, aborted: aborted, timed_out: aborted}}
""", "source.yaml")
    library.add_from_behavior("failing_watch", source, "watch")
    library.add_from_behavior("odd_one", source, "odd")
    path = behavior(tmp_path, """
format: 1
name: reuse
start: first
outcomes: [succeeded, aborted, odd_end]
states:
  first: {library: failing_watch, transitions: {succeeded: aborted, aborted: second, detected_event: aborted}}
  second: {library: odd_one, transitions: {succeeded: aborted, other: odd_end, aborted: aborted, timed_out: aborted}}
""")
    ex = run(path, services)
    assert ex.outcome == "odd_end"
    assert [(p, n.outcome) for p, n in ex.nodes.items()] == [("first", "aborted"), ("first/work", "aborted"),
                                                             ("second", "other")]


def test_stop_from_deep_inside_preempts_every_level(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: deep
start: outer
states:
  outer:
    block: test_event
    params: {after: 60}
    transitions: {succeeded: succeeded, aborted: aborted, detected_event: aborted}
    machine:
      start: inner
      outcomes: [succeeded, aborted]
      states:
        inner:
          block: test_event
          params: {after: 60}
          transitions: {succeeded: succeeded, aborted: aborted, detected_event: aborted}
          machine:
            start: work
            outcomes: [succeeded, aborted]
            states:
              work: {block: test_outcome, params: {delay: 60}, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    ex = Executor(load_behavior(path), services)
    result: list[str] = []
    runner = threading.Thread(target=lambda: result.append(ex.run()))
    runner.start()
    deadline = time.monotonic() + 5
    while ex.active_path != "outer/inner/work" and time.monotonic() < deadline:
        time.sleep(0.01)
    assert ex.active_path == "outer/inner/work"
    stopped_at = time.monotonic()
    ex.stop()
    runner.join(5)
    assert result == ["preempted"]
    assert time.monotonic() - stopped_at < 1.0
    assert {p: n.outcome for p, n in ex.nodes.items()} == {
        "outer": "preempted", "outer/inner": "preempted", "outer/inner/work": "preempted"}


def test_a_container_event_stops_its_child(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: wait_for_handoff
start: watch
states:
  watch:
    block: test_event
    params: {after: 0.1}
    transitions: {succeeded: aborted, aborted: aborted, detected_event: after}
    machine:
      start: long_wait
      outcomes: [succeeded, aborted]
      states:
        long_wait: {block: test_outcome, params: {delay: 30}, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
  after: {block: test_outcome, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    started = time.monotonic()
    ex = run(path, services)
    assert ex.outcome == "succeeded" and time.monotonic() - started < 5
    assert ex.nodes["watch"].outcome == "detected_event"
    assert ex.nodes["watch/long_wait"].outcome == "preempted"


def test_a_child_that_finishes_first_ends_its_container(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: quick_child
start: watch
states:
  watch:
    block: test_event
    params: {after: 30}
    transitions: {succeeded: succeeded, aborted: aborted, detected_event: aborted}
    machine:
      start: quick
      outcomes: [succeeded, aborted]
      states:
        quick: {block: test_outcome, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    started = time.monotonic()
    ex = run(path, services)
    assert ex.outcome == "succeeded" and time.monotonic() - started < 5
    assert ex.nodes["watch"].outcome == "succeeded"


def test_a_failing_block_aborts_with_its_reason(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: broken
start: a
states:
  a: {block: test_outcome, params: {fail: true}, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    ex = run(path, services)
    assert ex.outcome == "aborted" and "the test block broke" in ex.reason


def test_a_single_node_runs_alone(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: one
start: a
states:
  a: {block: test_outcome, params: {outcome: timed_out}, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: b}}
  b: {block: test_outcome, params: {fail: true}, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    loaded = load_behavior(path)
    assert run_node(loaded.machine.states["a"], "a", services) == ("timed_out", "")
    assert run_node(loaded.machine.states["b"], "b", services)[0] == "aborted"


def test_step_mode_waits_for_each_step(tmp_path, services):
    path = behavior(tmp_path, """
format: 1
name: steps
start: a
states:
  a: {block: test_outcome, transitions: {succeeded: b, other: aborted, aborted: aborted, timed_out: aborted}}
  b: {block: test_outcome, transitions: {succeeded: c, other: aborted, aborted: aborted, timed_out: aborted}}
  c: {block: test_outcome, transitions: {succeeded: succeeded, other: aborted, aborted: aborted, timed_out: aborted}}
""")
    ex = Executor(load_behavior(path), services, step_mode=True)
    runner = threading.Thread(target=ex.run)
    runner.start()
    time.sleep(0.2)  # nothing may start without a step: give it the chance to misbehave
    assert ex.nodes["a"].status == "waiting" and ex.nodes["a"].outcome == ""   # not started: no `> a` yet
    ex.step()
    deadline = time.monotonic() + 5
    while ex.nodes["a"].status != "done" and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    assert ex.nodes["b"].outcome == "" and ex.active_path == "b"
    ex.resume()
    runner.join(5)
    assert ex.outcome == "succeeded"


@pytest.mark.parametrize("path", sorted(BAD.glob("*.yaml")), ids=lambda p: p.stem)
def test_bad_files_are_rejected_with_the_expected_message(path: Path):
    expected = path.read_text().splitlines()[0].removeprefix("# expect: ")
    with pytest.raises(BehaviorError) as err:
        load_behavior(path)
    assert expected in str(err.value), str(err.value)
    assert str(path) in str(err.value)


scalars = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True),
                    st.text(max_size=8), st.sampled_from(["sleep", "state_machine", "succeeded", "a", "b"]))
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.sampled_from(["format", "name", "start", "states", "outcomes", "block", "params",
                                     "transitions", "machine", "library", "a", "b", "seconds", "file"]), inner,
                    max_size=5)),
    max_leaves=25)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(documents)
def test_no_yaml_input_crashes_the_loader(tmp_path, document):
    path = tmp_path / "fuzz.yaml"
    path.write_text(yaml.safe_dump({"format": 1, **document} if isinstance(document, dict) else document))
    try:
        load_behavior(path)
    except BehaviorError as err:
        assert err.problems and all(line.startswith(str(path)) or "cannot read" in line for line in err.problems)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(max_size=200))
def test_no_text_crashes_the_loader(tmp_path, text):
    path = tmp_path / "fuzz.yaml"
    path.write_text(text)
    try:
        load_behavior(path)
    except BehaviorError:
        pass


@pytest.mark.parametrize("duration, outcome", [(20.0, "timed_out"), (3.0, "aborted")])
def test_position_priority_gives_timed_out_when_the_arm_gave_up_at_the_timeout(duration: float, outcome: str):
    """Regression: the service's "still 6.1 cm from the goal after 20.0 s" was an abort, so a
    behavior's `timed_out` transition (e.g. grasp from where the reach got to) never fired."""
    from types import SimpleNamespace

    from lcmtypes import position_priority_result_t

    from executive.blocks import registry
    from rosco.actions import GoalStatus

    result = position_priority_result_t()
    result.duration = duration
    handle = SimpleNamespace(status=GoalStatus.ABORTED, result=result,
                             text=f"the right tool frame is still 6.1 cm and 3.7 deg from the goal after {duration} s")
    services = SimpleNamespace(call=lambda spec, goal, cancelled, timeout=None: (handle, False))
    ctx = BlockContext("reach", "reach", threading.Event(), services, None)
    block = registry()["position_priority"]
    params = {p.name: p.default for p in block.params}
    params.update(timeout=20.0)
    assert block().run(ctx, params) == outcome
