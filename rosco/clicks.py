"""Clicked points: a person picks a 3D point (`rosco click X Y Z --frame F`, or a 3D view), and a
waiting block (the executive's create_origin) takes it.

Only clicks that arrive while someone waits count: a stale click from minutes ago must never
place a frame.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from lcmtypes import point_stamped_t

from rosco.bus import Bus
from rosco.clock import Clock

CLICKED_POINT_CHANNEL = "clicked_point"


@dataclass(frozen=True)
class ClickedPoint:
    frame: str
    xyz: np.ndarray
    stamp: float        # clock seconds of the click


def publish_click(bus: Bus, clock: Clock, xyz: tuple[float, float, float], frame: str) -> point_stamped_t:
    msg = point_stamped_t()
    msg.header.utime, msg.header.frame_id = clock.now_utime(), frame
    msg.point = [float(v) for v in xyz]
    bus.publish(CLICKED_POINT_CHANNEL, msg)
    return msg


def wait_for_click(bus: Bus, clock: Clock, timeout: float,
                   stop: threading.Event | None = None) -> ClickedPoint | None:
    """The first point clicked from now on, or None after `timeout` clock seconds (or on `stop`).

    The bus must be started (its thread delivers the click).
    """
    clicks: list[point_stamped_t] = []
    arrived = threading.Event()

    def on_click(msg: point_stamped_t) -> None:
        if msg.header.frame_id and np.all(np.isfinite(msg.point)):
            clicks.append(msg)
            arrived.set()

    sub = bus.subscribe(CLICKED_POINT_CHANNEL, point_stamped_t, on_click)
    try:
        clock.wait_until(arrived.is_set, timeout, poll=0.02, stop=stop)
    finally:
        bus.unsubscribe(sub)
    if not clicks:
        return None
    msg = clicks[0]
    return ClickedPoint(msg.header.frame_id, np.array(msg.point, dtype=float), msg.header.utime / 1e6)
