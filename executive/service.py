"""The executive process: runs behaviors on command over LCM and publishes its status.

Commands (`executive/command`): run a behavior file, run one node of it, stop, step,
continue. A file outside the folders behaviors may be read from (executive.confine), or named
by a relative path, is refused before it is opened, with the reason in the status. Status
(`executive/status`, on every change and at 2 Hz): the active node's path in the hierarchy,
each node's outcome and duration, the reason for an abort.
"""
from __future__ import annotations

import threading
import uuid
from pathlib import Path

from executive import confine
from executive.behavior import load_behavior
from executive.engine import Executor, NodeStatus, run_node
from executive.services import Services
from lcmtypes import executive_command_t, executive_status_t, node_status_t
from rosco.channels import LEARNING_MODES
from rosco.errors import UserError
from rosco.process import ProcessContext
from rosco.runs import COMMAND_CHANNEL, STATUS_CHANNEL

STATUS_PERIOD_S = 0.5
TAG_SEARCH_S = 10.0


class ExecutiveService:
    """One run at a time; every change of it is published."""

    def __init__(self, ctx: ProcessContext) -> None:
        self.ctx = ctx
        self.services = Services(ctx.bus, ctx.clock)
        self._lock = threading.RLock()  # _set() is also called with it held
        self._executor: Executor | None = None
        self._node_cancel: threading.Event | None = None
        self.status = executive_status_t()
        self.status.state = "idle"
        self._all_nodes: dict[str, NodeStatus] = {}
        ctx.bus.subscribe(COMMAND_CHANNEL, executive_command_t, self._on_command)

    def _on_command(self, cmd: executive_command_t) -> None:
        handler = {"run": self._run, "run_node": self._run, "stop": self.stop_run, "step": self._step,
                   "continue": self._continue}.get(cmd.command)
        if handler is None:
            self.ctx.log.warning("unknown executive command %r", cmd.command)
            return
        handler(cmd)

    def _run(self, cmd: executive_command_t) -> None:
        with self._lock:
            if self.status.state in ("running", "paused", "stopping"):
                self.ctx.log.warning("ignored '%s %s': a run is in progress (%s)", cmd.command, cmd.file,
                                     self.status.behavior)
                return
            run_id = cmd.run_id or uuid.uuid4().hex[:8]
            self._all_nodes = {}
            try:
                path = _runnable(cmd)
            except UserError as err:   # refused before the file is opened: nothing of it is read
                self.ctx.log.warning("refused '%s': %s", cmd.command, err)
                self._set(behavior=cmd.file, run_id=run_id, state="idle", active_path="", last_outcome="invalid",
                          reason=str(err), nodes=[], complete=True)
                return
            self._set(behavior=cmd.file, run_id=run_id, state="running", active_path="", last_outcome="",
                      reason="", nodes=[], complete=True)
        threading.Thread(target=self._execute, args=(cmd, path), daemon=True, name="run").start()

    def _execute(self, cmd: executive_command_t, path: Path) -> None:
        try:
            behavior = load_behavior(path)
        except UserError as err:
            self._set(state="idle", last_outcome="invalid", reason=str(err))
            return
        if cmd.learning_mode not in ("", *LEARNING_MODES):
            self._set(state="idle", last_outcome="invalid",
                      reason=f"executive command 'run': field 'learning_mode' is {cmd.learning_mode!r}: "
                             f"use {', '.join(LEARNING_MODES)} or leave it empty")
            return
        self.services.learning_mode = cmd.learning_mode
        if cmd.deployment:
            problem = self._bind_task_frame(cmd.deployment, cmd.home or "default")
            if problem:
                self._set(state="idle", last_outcome="aborted", reason=problem)
                return
        if cmd.command == "run_node":
            states = dict(behavior.walk())
            if cmd.node not in states:
                self._set(state="idle", last_outcome="invalid",
                          reason=f"{cmd.file}: no node '{cmd.node}'; nodes: {', '.join(states)}")
                return
            self._node_cancel = threading.Event()
            block, started = states[cmd.node].block.name, self.ctx.clock.now()
            self._set(active_path=cmd.node, behavior=behavior.name,
                      nodes=[_node(cmd.node, block, "active", "", 0.0, "")])
            outcome, reason = run_node(states[cmd.node], cmd.node, self.services, self._node_cancel)
            self._set(state="idle", active_path="", last_outcome=outcome, reason=reason,
                      nodes=[_node(cmd.node, block, "done", outcome, self.ctx.clock.now() - started, reason)])
            return
        executor = Executor(behavior, self.services, step_mode=cmd.step_mode, on_status=self._on_progress)
        with self._lock:
            self._executor = executor
        self._set(behavior=behavior.name, state="paused" if cmd.step_mode else "running")
        outcome = executor.run()
        with self._lock:
            self._executor = None
            self._set(state="idle", active_path="", last_outcome=outcome, reason=executor.reason,
                      nodes=[_as_msg(n) for n in executor.nodes.values()], complete=True)

    def _bind_task_frame(self, name: str, home: str) -> str | None:
        """task_frame := the deployment's tag pose composed with its offset (thesis 2.3)."""
        from homes.deployments import DeploymentError, DeploymentStore, tag_not_in_view

        try:
            deployment = DeploymentStore(home).get(name)
        except DeploymentError as err:
            return str(err)
        if not self.services.look_for_tag(deployment.tag_id, TAG_SEARCH_S, threading.Event()):
            return tag_not_in_view(deployment, home)
        self.services.set_frame("task_frame", deployment.tag_frame, deployment.offset.transform())
        return None

    def _on_progress(self, executor: Executor, node: NodeStatus | None) -> None:
        """A change: only the node that changed goes out now; every node at the heartbeat."""
        if node is None:
            return
        with self._lock:
            self._all_nodes = executor.nodes
            self._set(nodes=[_as_msg(node)], complete=False,
                      active_path=node.path if node.status == "active" else executor.active_path)

    def stop_run(self, _cmd: executive_command_t | None = None) -> None:
        with self._lock:
            executor, node_cancel = self._executor, self._node_cancel
        if executor is not None:
            self._set(state="stopping")
            executor.stop()
        if node_cancel is not None:
            node_cancel.set()

    def _step(self, _cmd: executive_command_t) -> None:
        if self._executor is not None:
            self._executor.step()

    def _continue(self, _cmd: executive_command_t) -> None:
        if self._executor is not None:
            self._set(state="running")
            self._executor.resume()

    def _set(self, **fields: object) -> None:
        with self._lock:
            for key, value in fields.items():
                setattr(self.status, key, value)
            self.status.n = len(self.status.nodes)
            self.status.header.utime = self.ctx.clock.now_utime()
            self.ctx.bus.publish(STATUS_CHANNEL, self.status)

    def heartbeat(self) -> None:
        with self._lock:
            nodes = [_as_msg(n) for n in self._all_nodes.values()] if self._all_nodes else list(self.status.nodes)
            self._set(nodes=nodes, complete=True)


def _runnable(cmd: executive_command_t) -> Path:
    """The command's file, resolved, if the executive may read it (executive.confine); else UserError."""
    where = f"executive command '{cmd.command}': field 'file'"
    if not cmd.file:
        raise UserError(f"{where}: empty; name the behavior file to run")
    if not Path(cmd.file).is_absolute():
        raise UserError(f"{where}: '{cmd.file}' is a relative path; send an absolute one (`rosco run` does)")
    try:
        return confine.runnable(cmd.file)
    except confine.OutsideRoots as err:
        raise err.at(where) from None


def _as_msg(node: NodeStatus) -> node_status_t:
    return _node(node.path, node.block, node.status, node.outcome, node.duration_s, node.reason)


def _node(path: str, block: str, status: str, outcome: str, duration: float, reason: str) -> node_status_t:
    node = node_status_t()
    node.path, node.block, node.status, node.outcome = path, block, status, outcome
    node.duration_s, node.reason = duration, reason
    return node


def main() -> None:
    ctx = ProcessContext("executive")
    service = ExecutiveService(ctx)
    ctx.bus.start()
    ctx.log.info("executive ready on %s", ctx.bus.url)
    while not ctx.stop.wait(STATUS_PERIOD_S):  # wall time: a status heartbeat, like the actions'
        service.heartbeat()
    service.stop_run()
    service.services.close()
    ctx.close()


if __name__ == "__main__":
    main()
