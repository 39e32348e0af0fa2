"""Local control of the holonomic base: following a plan, settling on a pose, not hitting things.

The PR2 base is omnidirectional, so translation and rotation are controlled apart: the base
drives toward a look-ahead point on the path (pure pursuit) while it turns to face the way it
goes (its laser looks forward) where it has room to turn, and in the last metre it turns to the
goal's heading instead; near the goal it closes the remaining error holonomically. Speeds
follow a braking profile (v <= sqrt(2 a d)), so the base stops on the goal, not past it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from skimage.measure import points_in_poly

from services.base import geometry
from services.base.planner import CIRCUMSCRIBED_RADIUS_M, FOOTPRINT, FOOTPRINT_PADDING_M

# docs/pr2.md §Navigation: navigation runs slower than the base allows (0.55 m/s, 1.0 rad/s).
NAV_SPEED_MPS = 0.5
NAV_TURN_RPS = 1.0
NAV_ACCEL_MPS2 = 1.0
NAV_TURN_ACCEL_RPS2 = 2.0
BRAKE_MPS2 = 0.5            # the braking profiles' decelerations (the base could do 2)
BRAKE_RPS2 = 1.0
GAIN_PER_S = 3.0            # proportional gain of the last centimetres
YAW_GAIN_PER_S = 2.5
LOOKAHEAD_M = 0.5
FACE_GOAL_WITHIN_M = 1.0    # turn to the goal's heading over the last metre
APPROACH_M = 0.35           # closer than this to the goal, drive straight at it
SMALL_TURN_RAD = math.radians(10.0)   # turns this small swing the corners out little
TURN_CLEARANCE_M = CIRCUMSCRIBED_RADIUS_M + FOOTPRINT_PADDING_M + 0.02
BLIND_SPEED_MPS = 0.25      # sliding sideways or backwards, where the laser sees less
COLLISION_PADDING_M = 0.01  # under the planner's: a planned path is never "blocked" by the map
COLLISION_HORIZON_S = 0.6
COLLISION_STEP_S = 0.1
COLLISION_RANGE_M = 1.6


@dataclass(frozen=True)
class Limits:
    speed: float = NAV_SPEED_MPS
    turn: float = NAV_TURN_RPS
    accel: float = NAV_ACCEL_MPS2
    turn_accel: float = NAV_TURN_ACCEL_RPS2


def settle_twist(pose: np.ndarray, goal: np.ndarray, limits: Limits) -> np.ndarray:
    """Base-frame twist (vx, vy, wz) that closes the gap to `goal` holonomically."""
    delta = goal[:2] - pose[:2]
    distance = float(np.hypot(*delta))
    speed = min(limits.speed, math.sqrt(2 * BRAKE_MPS2 * distance), GAIN_PER_S * distance)
    world = delta / distance * speed if distance > 1e-9 else np.zeros(2)
    yaw_error = geometry.wrap(goal[2] - pose[2])
    turn = float(np.clip(YAW_GAIN_PER_S * yaw_error, -limits.turn, limits.turn))
    turn = math.copysign(min(abs(turn), math.sqrt(2 * BRAKE_RPS2 * abs(yaw_error))), turn)
    return np.array([*_to_base(world, pose[2]), turn])


def _to_base(world: np.ndarray, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1]])


class PathFollower:
    """Pure pursuit along a planned path, then a holonomic approach to the goal pose.

    The base is square: turning swings its corners out to the circumscribed radius. So it turns
    only where `clearance` (the costmap's room at its centre) allows that, turning on the spot
    first when it faces away from the way to go; where there is no room it slides along the path
    as it is (holonomic) until there is.
    """

    def __init__(self, path: np.ndarray, goal: np.ndarray, clearance: Callable[[np.ndarray], float],
                 limits: Limits = Limits()) -> None:
        self.path, self.goal, self.clearance, self.limits = path, goal, clearance, limits
        self._arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
        self._index = 0

    def _closest(self, pose: np.ndarray) -> int:
        """The nearest path point, searched forward from the last one (paths may pass close to themselves)."""
        window = slice(self._index, min(self._index + 40, len(self.path)))
        d = np.hypot(*(self.path[window] - pose[:2]).T)
        self._index += int(np.argmin(d))
        return self._index

    def ahead(self, pose: np.ndarray, skip_m: float, length_m: float) -> np.ndarray:
        """The path's points from `skip_m` to `skip_m + length_m` beyond the base."""
        i = self._closest(pose)
        start, end = self._arc[i] + skip_m, self._arc[i] + skip_m + length_m
        return self.path[(self._arc >= start) & (self._arc <= end)]

    def remaining(self, pose: np.ndarray) -> float:
        i = self._closest(pose)
        return float(self._arc[-1] - self._arc[i] + np.hypot(*(self.path[i] - pose[:2])))

    def twist(self, pose: np.ndarray) -> tuple[np.ndarray, str]:
        """The base-frame twist for this control tick, and the phase it belongs to."""
        remaining = self.remaining(pose)
        to_goal = float(np.hypot(*(self.goal[:2] - pose[:2])))
        if remaining < APPROACH_M or to_goal < APPROACH_M / 2:
            return settle_twist(pose, self.goal, self.limits), "aligning"
        i = self._index
        target_arc = self._arc[i] + LOOKAHEAD_M
        j = min(int(np.searchsorted(self._arc, target_arc)), len(self.path) - 1)
        direction = self.path[j] - pose[:2]
        norm = float(np.hypot(*direction))
        direction = direction / norm if norm > 1e-9 else np.zeros(2)
        travel = math.atan2(direction[1], direction[0])
        heading = self.goal[2] if remaining < FACE_GOAL_WITHIN_M else travel
        heading_error = geometry.wrap(heading - pose[2])
        travel_error = geometry.wrap(travel - pose[2])
        if abs(heading_error) < SMALL_TURN_RAD or self.clearance(pose) >= TURN_CLEARANCE_M:
            turn = float(np.clip(YAW_GAIN_PER_S * heading_error, -self.limits.turn, self.limits.turn))
            facing = remaining < FACE_GOAL_WITHIN_M
            scale = 1.0 if facing else max(0.0, math.cos(travel_error))
        else:
            turn = 0.0
            scale = 1.0 if abs(travel_error) < math.radians(60) else BLIND_SPEED_MPS / self.limits.speed
        speed = min(self.limits.speed * scale, math.sqrt(2 * BRAKE_MPS2 * remaining))
        return np.array([*_to_base(direction * speed, pose[2]), turn]), "driving"


class RateLimiter:
    """Keeps successive twists within the acceleration limits (smooth for the base and the laser)."""

    def __init__(self, limits: Limits, dt: float) -> None:
        self.limits, self.dt = limits, dt
        self.last = np.zeros(3)

    def __call__(self, wanted: np.ndarray) -> np.ndarray:
        step_linear, step_turn = self.limits.accel * self.dt, self.limits.turn_accel * self.dt
        delta = wanted[:2] - self.last[:2]
        norm = float(np.hypot(*delta))
        if norm > step_linear:
            delta *= step_linear / norm
        turn = self.last[2] + float(np.clip(wanted[2] - self.last[2], -step_turn, step_turn))
        self.last = np.array([self.last[0] + delta[0], self.last[1] + delta[1], turn])
        return self.last.copy()

    def reset(self) -> None:
        self.last = np.zeros(3)


def _padded_footprint(padding: float) -> np.ndarray:
    radius = np.hypot(FOOTPRINT[:, 0], FOOTPRINT[:, 1])
    return FOOTPRINT * ((radius + padding) / radius)[:, None]


_CHECKED_FOOTPRINT = _padded_footprint(COLLISION_PADDING_M)


def safe_twist(points: np.ndarray, twist: np.ndarray, horizon_s: float = COLLISION_HORIZON_S) -> np.ndarray | None:
    """`twist`, or the nearest variant of it that hits nothing, or None if every variant would.

    A square base that turns while it passes a corner swings its own corners out: going straight
    on and turning later (or turning on the spot) is often free when the blend is not.
    """
    for variant in (twist, twist * (1.0, 1.0, 0.0), twist * (0.5, 0.5, 1.0), twist * (0.0, 0.0, 1.0)):
        if not np.any(np.abs(variant) > 1e-4):
            continue
        if not predicted_collision(points, variant, horizon_s):
            return variant
    return None


def predicted_collision(points: np.ndarray, twist: np.ndarray, horizon_s: float = COLLISION_HORIZON_S) -> bool:
    """True if driving `twist` (base frame) for `horizon_s` brings the footprint onto a laser point.

    `points` are the laser's returns in the current base frame. Points already inside the footprint
    count only if the motion goes toward them, so a base that touches something can back off.
    """
    if not len(points) or not np.any(np.abs(twist) > 1e-4):
        return False
    near = points[np.hypot(points[:, 0], points[:, 1]) < COLLISION_RANGE_M]
    if not len(near):
        return False
    already = points_in_poly(near, _CHECKED_FOOTPRINT)
    pose = np.zeros(3)
    steps = max(int(math.ceil(horizon_s / COLLISION_STEP_S)), 1)
    for _ in range(steps):
        pose = geometry.compose(pose, twist * (horizon_s / steps))
        local = geometry.transform_points(geometry.inverse(pose), near)
        inside = points_in_poly(local, _CHECKED_FOOTPRINT)
        if np.any(inside & ~already):
            return True
        if np.any(already):
            # Touching already: moving must take the touched points farther from the centre.
            before = np.hypot(near[already, 0], near[already, 1])
            after = np.hypot(local[already, 0], local[already, 1])
            if np.any(after < before - 1e-3):
                return True
    return False
