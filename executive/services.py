"""What blocks reach the robot through: the bus, the sim clock, frames, and action clients.

Clients are made on first use and shared by every node of a run, so a behavior of many
nodes opens each action's channels once.
"""
from __future__ import annotations

import threading
from typing import Any

from lcmtypes import detect_tags_goal_t

from rosco.actions import ActionClient
from rosco.bus import Bus
from rosco.channels import DETECT_TAGS, ActionSpec
from rosco.clock import Clock
from rosco.frames import Transform, TransformBuffer, publish_transforms, transform_msg

NAMED_FRAME_PERIOD_S = 1.0  # named frames are re-sent so late listeners learn them too
TAG_FRAME_WAIT_S = 2.0      # for a tag frame perception published with its detect_tags result


class Services:
    def __init__(self, bus: Bus, clock: Clock | None = None) -> None:
        self.bus = bus
        self.clock = clock or Clock(bus)
        self._frames: TransformBuffer | None = None
        self._clients: dict[str, ActionClient] = {}
        self._lock = threading.Lock()
        self._named: dict[str, tuple[str, Transform]] = {}
        self._stop = threading.Event()
        self._republisher: threading.Thread | None = None
        self.learning_mode = ""     # the run's override of every learning node's mode ("" = as written)

    @property
    def frames(self) -> TransformBuffer:
        with self._lock:
            if self._frames is None:
                self._frames = TransformBuffer(self.bus, self.clock)
            return self._frames

    def client(self, spec: ActionSpec) -> ActionClient:
        with self._lock:
            if spec.name not in self._clients:
                self._clients[spec.name] = ActionClient(self.bus, self.clock, spec)
            return self._clients[spec.name]

    def look_for_tag(self, tag_id: int, search_s: float, cancelled: threading.Event) -> bool:
        """Asks perception to look for the tag now: one look when its frame is known already (to
        refresh it), else a search of up to `search_s`. True when tag_<id> is known afterwards,
        seen now or at its last known pose. Perception does not look unless asked."""
        frame = f"tag_{tag_id}"
        known = frame in self.frames.frames()
        seen = self._detect(tag_id, 0.0 if known else search_s, cancelled)
        if seen and not known:     # the frame went out on tf just before the result
            self.clock.wait_until(lambda: frame in self.frames.frames(), TAG_FRAME_WAIT_S, stop=cancelled)
        return frame in self.frames.frames()

    def refresh_tag(self, tag_id: int, cancelled: threading.Event) -> bool:
        """One look for the tag from here: True when it was seen now (its pose re-estimated)."""
        return self._detect(tag_id, 0.0, cancelled)

    def _detect(self, tag_id: int, timeout_s: float, cancelled: threading.Event) -> bool:
        goal = detect_tags_goal_t()
        goal.ids, goal.n, goal.timeout_s = [tag_id], 1, timeout_s
        handle, _ = self.call(DETECT_TAGS, goal, cancelled, timeout=timeout_s + 15.0)
        return handle.result is not None and not handle.result.n_missing

    def set_frame(self, name: str, parent: str, transform: Transform) -> None:
        """A named frame (frozen, origin, tag, face, task): kept at its last pose, shared on tf."""
        with self._lock:
            self._named[name] = (parent, transform)
            if self._republisher is None:
                self._republisher = threading.Thread(target=self._republish, daemon=True, name="named-frames")
                self._republisher.start()
        self.frames.add(parent, name, self.clock.now(), transform, is_static=True)
        self._send_named([name])

    def named_frame(self, name: str) -> tuple[str, Transform] | None:
        """A named frame's parent and pose, as last set (None: never set)."""
        with self._lock:
            return self._named.get(name)

    def _send_named(self, names: list[str]) -> None:
        utime = self.clock.now_utime()
        with self._lock:
            items = [(n, *self._named[n]) for n in names if n in self._named]
        publish_transforms(self.bus, [transform_msg(parent, name, utime, t, is_static=True)
                                      for name, parent, t in items])

    def _republish(self) -> None:
        while not self._stop.wait(NAMED_FRAME_PERIOD_S):  # wall time: liveness of shared state
            with self._lock:
                names = list(self._named)
            self._send_named(names)

    def call(self, spec: ActionSpec, goal: Any, cancelled: threading.Event, timeout: float | None = None,
             server_timeout: float = 10.0) -> tuple[Any, bool]:
        """Sends a goal and waits for it; cancels it if the node is cancelled or `timeout` (sim s) passes.

        Returns the goal handle and whether the timeout ended it.
        """
        handle = self.client(spec).send_goal(goal, server_timeout=server_timeout)
        started = self.clock.now()
        while not handle.wait(0.02):
            late = timeout is not None and self.clock.now() - started > timeout
            if cancelled.is_set() or late:
                handle.cancel()
                handle.wait(2.0)
                return handle, late and not cancelled.is_set()
        return handle, False

    def close(self) -> None:
        self._stop.set()
        for client in self._clients.values():
            client.close()
        if self._frames is not None:
            self._frames.close()
