"""How other processes use the base: goals by (x, y, yaw) in a frame, the pose estimate, the initial pose.

    base = BaseClient(bus, clock)
    base.set_initial_pose(2.5, 2.0, 0.0)                 # like rviz's "2D pose estimate"
    handle = base.navigate(4.35, 1.1, 0.0)               # in "map"; blocks until done
    handle = base.navigate_refined(0.05, 0.0, 0.0)       # 5 cm forward ("base_footprint")
"""
from __future__ import annotations

import math
import threading
from typing import Any, Callable

from lcmtypes import base_pose_t, navigate_goal_t

from rosco.actions import ActionClient, ClientGoalHandle
from rosco.actions.client import DEFAULT_LOST_TIMEOUT_S
from rosco.bus import Bus
from rosco.channels import NAVIGATE, NAVIGATE_REFINED
from rosco.clock import Clock
from services.base import INITIAL_POSE_CHANNEL, POSE_CHANNEL


def navigate_goal(x: float, y: float, yaw: float, frame: str = "map") -> navigate_goal_t:
    """A base_footprint goal at (x, y) facing `yaw` (rad), in `frame`."""
    goal = navigate_goal_t()
    goal.frame = frame
    goal.pose.position = [float(x), float(y), 0.0]
    goal.pose.orientation = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
    return goal


class BaseClient:
    """Both base actions, the localizer's estimate, and the initial pose."""

    def __init__(self, bus: Bus, clock: Clock, lost_timeout: float = DEFAULT_LOST_TIMEOUT_S) -> None:
        self.bus, self.clock = bus, clock
        self.navigate_action = ActionClient(bus, clock, NAVIGATE, lost_timeout=lost_timeout)
        self.refined_action = ActionClient(bus, clock, NAVIGATE_REFINED, lost_timeout=lost_timeout)
        self.estimate: base_pose_t | None = None
        self._estimated = threading.Condition()
        self._sub = bus.subscribe(POSE_CHANNEL, base_pose_t, self._on_pose)

    def close(self) -> None:
        self.bus.unsubscribe(self._sub)
        self.navigate_action.close()
        self.refined_action.close()

    def _on_pose(self, msg: base_pose_t) -> None:
        with self._estimated:
            self.estimate = msg
            self._estimated.notify_all()

    def send_navigate(self, x: float, y: float, yaw: float, frame: str = "map", *,
                      feedback_cb: Callable[[Any], None] | None = None) -> ClientGoalHandle:
        return self.navigate_action.send_goal(navigate_goal(x, y, yaw, frame), feedback_cb=feedback_cb)

    def navigate(self, x: float, y: float, yaw: float, frame: str = "map", timeout: float = 120.0,
                 **kwargs: Any) -> ClientGoalHandle:
        """Obstacle-aware navigation; waits (wall time) and cancels on timeout."""
        return self.navigate_action.call(navigate_goal(x, y, yaw, frame), timeout=timeout, **kwargs)

    def send_navigate_refined(self, x: float, y: float, yaw: float, frame: str = "base_footprint", *,
                              feedback_cb: Callable[[Any], None] | None = None) -> ClientGoalHandle:
        return self.refined_action.send_goal(navigate_goal(x, y, yaw, frame), feedback_cb=feedback_cb)

    def navigate_refined(self, x: float, y: float, yaw: float, frame: str = "base_footprint",
                         timeout: float = 60.0, **kwargs: Any) -> ClientGoalHandle:
        """A short, blind, odometry-only move (relative to the robot by default)."""
        return self.refined_action.call(navigate_goal(x, y, yaw, frame), timeout=timeout, **kwargs)

    def set_initial_pose(self, x: float, y: float, yaw: float, stamp_utime: int = 0,
                         sigma_xy: float = 0.05, sigma_yaw: float = 0.05) -> None:
        """Tells the localizer where the base is on the map (at `stamp_utime`, default now)."""
        msg = base_pose_t()
        msg.header.utime, msg.header.frame_id = stamp_utime or self.clock.now_utime(), "map"
        msg.pose.position = [float(x), float(y), 0.0]
        msg.pose.orientation = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
        msg.sigma_xy, msg.sigma_yaw = sigma_xy, sigma_yaw
        self.bus.publish(INITIAL_POSE_CHANNEL, msg)

    def wait_for_estimate(self, predicate: Callable[[base_pose_t], bool], timeout_wall_s: float) -> bool:
        """True once an estimate satisfies `predicate` (e.g. localized near a pose)."""
        with self._estimated:
            return self._estimated.wait_for(lambda: self.estimate is not None and predicate(self.estimate),
                                            timeout_wall_s)
