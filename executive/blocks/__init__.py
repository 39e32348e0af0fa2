"""The building blocks: one module each, known to the executive only through this registry.

A block declares its parameters (`executive.params.Param`) and extra outcomes, and runs
as a cancellable task: `run(ctx, params) -> outcome`. Every block can end `succeeded`,
`aborted` or `preempted`. Adding a block is one module here with a `@register` class.
"""
from __future__ import annotations

import importlib
import pkgutil
import threading
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

from executive.params import Param

BASE_OUTCOMES = ("succeeded", "aborted", "preempted")


@dataclass
class BlockContext:
    """What a running block may use: the bus, the clock, frames, service clients, its cancel flag."""

    path: str                       # e.g. "open_drawer/grasp/close_gripper"
    name: str                       # the node's own name (frames it makes are named after it)
    cancelled: threading.Event
    services: Any                   # executive.services.Services: lazily made action clients
    log: Any
    reason: list[str] = field(default_factory=list)   # why it ended as it did, for the status and the run's output
    run_child: Callable[[], str] | None = None        # a `runs_child` container's child machine: run it, get its outcome

    def abort(self, why: str) -> str:
        self.reason.append(why)
        return "aborted"

    def report(self, what: str) -> None:
        """Says what decided the outcome, or what the robot said or sensed ("bump 35.2 m/s2 > 30"):
        it goes with the node's outcome into the status, so `rosco run` prints it."""
        self.reason.append(what)
        self.log.info("%s: %s", self.path, what)

    def sleep(self, seconds: float) -> bool:
        """Sleeps on the sim clock; False if the node was cancelled meanwhile."""
        return self.services.clock.sleep(seconds, self.cancelled)


class Block(ABC):
    """A building block; subclasses declare `name`, `params`, `outcomes` and implement run()."""

    name: ClassVar[str]
    doc: ClassVar[str]
    params: ClassVar[tuple[Param, ...]] = ()
    outcomes: ClassVar[tuple[str, ...]] = ()     # beyond succeeded/aborted/preempted
    container: ClassVar[bool] = False             # holds a child machine (gripper_event, learning)
    runs_child: ClassVar[bool] = False            # a container that runs its child itself, as a step of its own
                                                  # (learning: classify, run the child, verify); its outcomes are its own
    makes_frame: ClassVar[bool] = False           # creates a frame named after the node
    poses: ClassVar[dict[str, dict[str, float]]] = {}   # arm poses it moves to, radians by joint (`rosco blocks NAME`)

    @classmethod
    def all_outcomes(cls) -> tuple[str, ...]:
        return BASE_OUTCOMES + tuple(o for o in cls.outcomes if o not in BASE_OUTCOMES)

    @classmethod
    def param(cls, name: str) -> Param | None:
        return next((p for p in cls.params if p.name == name), None)

    @abstractmethod
    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        """Does the work; returns one of all_outcomes(). Must return soon after ctx.cancelled."""


_REGISTRY: dict[str, type[Block]] = {}


def register(cls: type[Block]) -> type[Block]:
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise RuntimeError(f"block '{cls.name}' registered twice")
    _REGISTRY[cls.name] = cls
    return cls


_IMPORTED = False


def registry() -> dict[str, type[Block]]:
    """Every block, by name (imports each module of this package, the first time)."""
    global _IMPORTED
    if not _IMPORTED:
        for info in pkgutil.iter_modules(__path__):
            importlib.import_module(f"{__name__}.{info.name}")
        _IMPORTED = True
    return dict(_REGISTRY)
