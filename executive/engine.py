"""Runs a behavior: the machine compiles to a `transitions` hierarchical state machine.

Each state is a node of a nested machine; a block's execution is a cancellable task on its
own thread, and its outcome fires the transition named after the node and the outcome.
Machine outcomes are pseudo-states (`@succeeded`); entering one fires the enclosing
container's outcome, which `transitions` resolves on the container (hierarchical bubbling).
Stop cancels every active task; `preempted` then propagates up through every level.
One engine thread fires all transitions, in order, so tasks never race on the machine.
"""
from __future__ import annotations

import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from transitions.extensions import HierarchicalMachine
from transitions.extensions.nesting import NestedState

from executive.behavior import Behavior, Machine, State
from executive.blocks import BlockContext

CHILD_POLL_S = 0.05     # how soon a runs_child container's cancel reaches its child machine

NestedState.separator = "/"
log = logging.getLogger("rosco.executive")


@dataclass
class NodeStatus:
    path: str
    block: str
    status: str = "pending"          # pending, active, done
    outcome: str = ""
    started: float = 0.0
    duration_s: float = 0.0
    reason: str = ""


@dataclass
class _Task:
    path: str
    cancelled: threading.Event = field(default_factory=threading.Event)
    thread: threading.Thread | None = None


class _Model:
    """The object `transitions` drives (its `state` is the active path)."""


class Executor:
    """One run of a behavior (or of one node), with stop, step and continue."""

    def __init__(self, behavior: Behavior, services: Any, step_mode: bool = False,
                 on_status: Callable[["Executor", NodeStatus | None], None] | None = None) -> None:
        self.behavior, self.services = behavior, services
        self.on_status = on_status
        self.nodes: dict[str, NodeStatus] = {path: NodeStatus(path, st.block.name) for path, st in behavior.walk()}
        self._states: dict[str, State] = dict(behavior.walk())
        self._events: queue.SimpleQueue[tuple[str, str]] = queue.SimpleQueue()
        self._tasks: dict[str, _Task] = {}
        self._lock = threading.Lock()
        self._step_mode = step_mode
        self._step_gate = threading.Semaphore(0)
        self._stopping = threading.Event()
        self._children: dict[str, Executor] = {}     # runs_child containers' child machines, running now
        self.outcome: str | None = None
        self.reason = ""
        self.model = _Model()
        self.machine = HierarchicalMachine(
            model=self.model, states=self._compile(behavior.machine, ""), initial=behavior.machine.start,
            transitions=self._transitions(behavior.machine, ""), auto_transitions=False,
            ignore_invalid_triggers=True, queued=False)

    # -- compiling --------------------------------------------------------------
    def _compile(self, machine: Machine, prefix: str) -> list[dict[str, Any]]:
        states: list[dict[str, Any]] = []
        for name, state in machine.states.items():
            path = f"{prefix}/{name}" if prefix else name
            entry: dict[str, Any] = {"name": name, "on_enter": self._entered(path, state),
                                     "on_exit": self._exited(path)}
            if state.child is not None and not state.block.runs_child:
                entry["children"] = self._compile(state.child, path)
                entry["initial"] = state.child.start
            states.append(entry)
        for outcome in machine.outcomes:
            states.append({"name": f"@{outcome}", "on_enter": self._reached_outcome(prefix, outcome)})
        return states

    def _transitions(self, machine: Machine, prefix: str) -> list[dict[str, str]]:
        out = []
        for name, state in machine.states.items():
            path = f"{prefix}/{name}" if prefix else name
            wiring = {"preempted": "preempted", **state.transitions}
            for outcome, target in wiring.items():
                dest = target if target in machine.states else f"@{target}"
                out.append({"trigger": f"{path}:{outcome}", "source": path,
                            "dest": f"{prefix}/{dest}" if prefix else dest})
            if state.child is not None and not state.block.runs_child:
                out.extend(self._transitions(state.child, path))
        return out

    # -- state callbacks (on the engine thread) ---------------------------------
    def _entered(self, path: str, state: State) -> Callable[..., None]:
        def enter(*_args: Any) -> None:
            node = self.nodes[path]
            gated = self._step_mode and state.child is None
            node.status = "waiting" if gated else "active"   # waiting: for `rosco step`, not yet started
            node.outcome, node.reason, node.started = "", "", self.services.clock.now()
            self._publish(node)
            if state.child is None or state.block.container:
                self._start_task(path, state)
        return enter

    def _exited(self, path: str) -> Callable[..., None]:
        def leave(*_args: Any) -> None:
            with self._lock:
                task = self._tasks.pop(path, None)
            if task is not None:
                task.cancelled.set()   # a container's end stops its child (and a child's end, the watcher)
            if self.nodes[path].status in ("active", "waiting"):
                self._finish_node(path, "preempted")  # left before it ended: stopped by its container
        return leave

    def _reached_outcome(self, prefix: str, outcome: str) -> Callable[..., None]:
        def reached(*_args: Any) -> None:
            if prefix:
                self._finish_node(prefix, outcome)
                self._events.put((prefix, outcome))
            else:
                self.outcome = outcome
        return reached

    # -- tasks ------------------------------------------------------------------
    def _start_task(self, path: str, state: State) -> None:
        task = _Task(path)
        with self._lock:
            self._tasks[path] = task
        if self._stopping.is_set():
            task.cancelled.set()
        task.thread = threading.Thread(target=self._run_block, args=(task, state), daemon=True,
                                       name=f"node-{path}")
        task.thread.start()

    def _run_block(self, task: _Task, state: State) -> None:
        node = self.nodes[task.path]
        if node.status == "waiting":
            while not self._step_gate.acquire(timeout=0.05):
                if task.cancelled.is_set():
                    self._events.put((task.path, "preempted"))
                    return
            node.status, node.started = "active", self.services.clock.now()   # its time starts now
            self._publish(node)
        ctx = BlockContext(task.path, state.name, task.cancelled, self.services, log)
        if state.block.runs_child and state.child is not None:
            ctx.run_child = self._child_runner(task, state.child)
        try:
            outcome = "preempted" if task.cancelled.is_set() else state.block().run(ctx, state.params)
        except Exception as exc:  # a block's failure aborts its node, never the executive
            log.exception("node %s failed", task.path)
            ctx.reason.append(f"{type(exc).__name__}: {exc}")
            outcome = "aborted"
        if task.cancelled.is_set() and outcome != "preempted" and not self._stopping.is_set():
            return  # stopped by its container: the container's outcome decides
        if outcome not in state.outcomes:
            ctx.reason.append(f"block {state.block.name} returned unknown outcome {outcome!r}")
            outcome = "aborted"
        self.nodes[task.path].reason = "; ".join(ctx.reason)
        self._finish_node(task.path, outcome)
        self._events.put((task.path, outcome))

    def _child_runner(self, task: _Task, machine: Machine) -> Callable[[], str]:
        """Runs a runs_child container's machine as a nested run: its nodes report under the
        container's path, and the container's cancel (its own end, stop) preempts it."""
        def run_child() -> str:
            child = Executor(Behavior(self.behavior.name, "", machine, self.behavior.path), self.services,
                             step_mode=self._step_mode, on_status=lambda _c, node: self._relay(task.path, node))
            with self._lock:
                self._children[task.path] = child
            done = threading.Event()

            def forward_cancel() -> None:
                while not done.wait(CHILD_POLL_S):
                    if task.cancelled.is_set():
                        child.stop()
                        return
            watcher = threading.Thread(target=forward_cancel, daemon=True, name=f"cancel-{task.path}")
            watcher.start()
            try:
                return child.run()
            finally:
                done.set()
                with self._lock:
                    self._children.pop(task.path, None)
        return run_child

    def _relay(self, prefix: str, node: NodeStatus | None) -> None:
        if node is None:
            return
        path = f"{prefix}/{node.path}"
        relayed = self.nodes[path]
        for name in ("status", "outcome", "started", "duration_s", "reason"):
            setattr(relayed, name, getattr(node, name))
        self._publish(relayed)

    def _finish_node(self, path: str, outcome: str) -> None:
        node = self.nodes[path]
        if node.status == "done":
            return
        node.status, node.outcome = "done", outcome
        node.duration_s = self.services.clock.now() - node.started
        if outcome == "aborted" and node.reason and not self.reason:
            self.reason = f"{path}: {node.reason}"
        self._publish(node)

    # -- running ----------------------------------------------------------------
    @property
    def active_path(self) -> str:
        path = str(self.model.state)
        with self._lock:
            child = self._children.get(path)
        return f"{path}/{child.active_path}" if child is not None else path

    def run(self) -> str:
        """Runs to a behavior outcome on this thread (the engine thread)."""
        self._entered_initial()
        while self.outcome is None:
            path, outcome = self._events.get()
            current = self.active_path
            if current != path and not current.startswith(path + "/"):
                continue  # from a node that is no longer active
            self.model.trigger(f"{path}:{outcome}")
        self._publish(None)
        return self.outcome

    def _entered_initial(self) -> None:
        # `transitions` enters the initial state without callbacks: enter it (and its initial
        # children) by hand, outermost first.
        path, machine = "", self.behavior.machine
        while True:
            name = machine.start
            path = f"{path}/{name}" if path else name
            state = machine.states[name]
            self._entered(path, state)()
            if state.child is None or state.block.runs_child:
                return
            machine = state.child

    def stop(self) -> None:
        """Preempts: every active node is cancelled; `preempted` propagates to the top."""
        self._stopping.set()
        with self._lock:
            tasks = list(self._tasks.values())
        for task in tasks:
            task.cancelled.set()

    def step(self) -> None:
        """In step mode: lets the next node start."""
        with self._lock:
            children = list(self._children.values())
        for child in children:
            child.step()
        if not children:
            self._step_gate.release()

    def resume(self) -> None:
        """Leaves step mode: the rest runs on its own."""
        self._step_mode = False
        with self._lock:
            children = list(self._children.values())
        for child in children:
            child.resume()
        self._step_gate.release()

    def _publish(self, node: NodeStatus | None) -> None:
        if self.on_status is not None:
            self.on_status(self, node)


def run_node(state: State, path: str, services: Any, cancelled: threading.Event | None = None) -> tuple[str, str]:
    """Runs one node alone (thesis 2.2.2: test node by node): (outcome, reason)."""
    ctx = BlockContext(path, state.name, cancelled or threading.Event(), services, log)
    started = time.monotonic()
    try:
        outcome = state.block().run(ctx, state.params)
    except Exception as exc:
        log.exception("node %s failed", path)
        return "aborted", f"{type(exc).__name__}: {exc}"
    log.info("node %s: %s after %.2f s", path, outcome, time.monotonic() - started)
    return outcome, "; ".join(ctx.reason)
