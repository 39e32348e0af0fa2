"""Joint-space paths through key frames, timed by ruckig, and the checks that refuse impossible ones.

Each stretch between two key frames is a ruckig trajectory: time-synchronised over the joints,
within each joint's velocity limit (the URDF's) and the acceleration and jerk limits below, and
lasting the time the goal asks for. Knot velocities are shape-preserving (PCHIP slopes, zero at
both ends and wherever a joint turns round): every key frame is passed exactly, and a joint that
keeps its value between two key frames holds still. With `stop_at_key_frames` every knot
velocity is zero and the stretches are phase-synchronised: straight lines in joint space (what a
collision-checked path needs). A stretch that cannot be done in the time asked (a joint would
pass its limits) is refused with the time it needs.

Why jerk limits: a spline whose acceleration jumps at the knots asks the servos for a step of
force; the arm then shakes, and the gripper's accelerometer reads a bump in free space.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory
from scipy.interpolate import PchipInterpolator

from pr2_description import HEAD_JOINTS, TORSO_JOINT, JointLimits

# The URDF has no acceleration or jerk limits; these are what the servos follow cleanly with the
# PR2's efforts (a shoulder asked for 40 rad/s^2 saturates its 30 N m and lags).
MAX_ACCELERATION = 6.0                         # rad/s^2, arm joints
MAX_JERK = 40.0                                # rad/s^3
HEAD_ACCELERATION, HEAD_JERK = 15.0, 150.0     # rad/s^2, rad/s^3: a light head, no accelerometer
TORSO_ACCELERATION, TORSO_JERK = 0.05, 0.5     # m/s^2, m/s^3
DURATION_SLACK = 1e-3                          # s a stretch may take over what was asked (rounding)


class GoalError(ValueError):
    """A goal that cannot be run as given; the message names the key frame and joint."""


class Path(Protocol):
    names: list[str]
    duration: float

    def position(self, t: float) -> np.ndarray: ...

    def velocity(self, t: float) -> np.ndarray: ...


@dataclass
class KeyFramePath:
    """Positions and velocities of `names` over [0, duration]; held at the ends outside it."""

    names: list[str]
    knot_times: np.ndarray          # (K + 1,), 0 first: the start; where each stretch really ends
    asked_times: np.ndarray         # (K + 1,): where the goal asked each key frame to be
    stretches: list[Trajectory]

    @property
    def duration(self) -> float:
        return float(self.knot_times[-1])

    def _at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        t = min(max(t, 0.0), self.duration)
        k = self.key_frame_at(t)
        position, velocity, _ = self.stretches[k].at_time(min(t - self.knot_times[k], self.stretches[k].duration))
        return np.array(position), np.array(velocity)

    def position(self, t: float) -> np.ndarray:
        return self._at(t)[0]

    def velocity(self, t: float) -> np.ndarray:
        if t <= 0.0 or t >= self.duration:
            return np.zeros(len(self.names))
        return self._at(t)[1]

    def key_frame_at(self, t: float) -> int:
        """Index (0-based, start excluded) of the key frame being approached at t."""
        return int(min(np.searchsorted(self.knot_times[1:], t, side="left"), len(self.knot_times) - 2))


def motion_limits(names: Sequence[str], limits: dict[str, JointLimits]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity (URDF), acceleration and jerk limits per joint."""
    velocity = np.array([limits[n].velocity for n in names])
    special = {TORSO_JOINT: (TORSO_ACCELERATION, TORSO_JERK)} | {n: (HEAD_ACCELERATION, HEAD_JERK) for n in HEAD_JOINTS}
    acceleration = np.array([special.get(n, (MAX_ACCELERATION, MAX_JERK))[0] for n in names])
    jerk = np.array([special.get(n, (MAX_ACCELERATION, MAX_JERK))[1] for n in names])
    return velocity, acceleration, jerk


def key_frame_path(names: list[str], start: np.ndarray, times: Sequence[float], positions: np.ndarray,
                   limits: dict[str, JointLimits], stop_at_key_frames: bool = False) -> KeyFramePath:
    """Path from `start` (t = 0, at rest) through key frames `positions` (K, n) at `times` (K,).

    A stretch that needs longer than asked takes what it needs (timing_problem says so).
    """
    asked = np.concatenate([[0.0], np.asarray(times, dtype=float)])
    knots = np.vstack([start, positions])
    max_velocity, max_acceleration, max_jerk = motion_limits(names, limits)
    if stop_at_key_frames or len(asked) == 2:
        slopes = np.zeros_like(knots)
    else:
        slopes = PchipInterpolator(asked, knots, axis=0).derivative()(asked)
        slopes[0] = slopes[-1] = 0.0
        slopes = np.clip(slopes, -max_velocity, max_velocity)
    generator = Ruckig(len(names))
    stretches, ends = [], [0.0]
    for k in range(len(asked) - 1):
        ends_at = (knots[k], slopes[k], knots[k + 1], slopes[k + 1])
        fastest = _stretch(generator, ends_at, (max_velocity, max_acceleration, max_jerk), 0.0, stop_at_key_frames)
        if fastest is None:
            raise GoalError(f"key frame {k + 1}: no motion reaches it within the joints' limits")
        stretch = fastest
        asked_s = float(asked[k + 1] - asked[k])
        if fastest.duration < asked_s:
            # Slower than it can go: the fastest motion slowed down as a whole (velocity, acceleration
            # and jerk limits scaled by s, s^2, s^3 stretch a motion from rest to rest by 1/s), so the
            # time asked is spent gently throughout rather than in a dash and a long coast.
            scale = fastest.duration / asked_s
            floor = np.maximum(np.abs(slopes[k]), np.abs(slopes[k + 1])) * 1.01
            gentle = (np.maximum(max_velocity * scale, floor), max_acceleration * scale ** 2, max_jerk * scale ** 3)
            stretch = _stretch(generator, ends_at, gentle, asked_s, stop_at_key_frames)
            if stretch is None or stretch.duration > asked_s + DURATION_SLACK:   # moving ends: not exact
                stretch = _stretch(generator, ends_at, (max_velocity, max_acceleration, max_jerk), asked_s,
                                   stop_at_key_frames) or fastest
        stretches.append(stretch)
        ends.append(ends[-1] + stretch.duration)
    return KeyFramePath(names, np.array(ends), asked, stretches)


def _stretch(generator: Ruckig, ends_at: tuple[np.ndarray, ...], limits: tuple[np.ndarray, ...],
             minimum_s: float, phase: bool) -> Trajectory | None:
    """One stretch from rest or a knot velocity to the next knot, or None if ruckig finds none."""
    start, start_velocity, goal, goal_velocity = ends_at
    request = InputParameter(len(start))
    request.current_position, request.current_velocity = start.tolist(), start_velocity.tolist()
    request.current_acceleration = [0.0] * len(start)
    request.target_position, request.target_velocity = goal.tolist(), goal_velocity.tolist()
    request.max_velocity, request.max_acceleration, request.max_jerk = (v.tolist() for v in limits)
    request.minimum_duration = minimum_s
    if phase:
        request.synchronization = Synchronization.Phase
    stretch = Trajectory(len(start))
    try:
        done = generator.calculate(request, stretch)
    except RuntimeError:
        return None
    return stretch if done in (Result.Working, Result.Finished) else None


def timing_problem(path: KeyFramePath) -> str | None:
    """None, or which key frame the joints cannot reach in the time asked, and the time they need."""
    for k, stretch in enumerate(path.stretches):
        asked = path.asked_times[k + 1] - path.asked_times[k]
        if stretch.duration > asked + DURATION_SLACK:
            return (f"key frame {k + 1}: the joints need {stretch.duration:.2f} s to get there within their "
                    f"velocity, acceleration and jerk limits, {asked:.2f} s were asked; allow at least "
                    f"{stretch.duration:.2f} s for that move")
    return None


@dataclass
class RampPath:
    """One joint at constant speed from start to goal (the torso at its velocity limit)."""

    names: list[str]
    start: float
    goal: float
    speed: float

    @property
    def duration(self) -> float:
        return abs(self.goal - self.start) / self.speed

    def position(self, t: float) -> np.ndarray:
        s = 1.0 if self.duration == 0 else min(max(t / self.duration, 0.0), 1.0)
        return np.array([self.start + s * (self.goal - self.start)])

    def velocity(self, t: float) -> np.ndarray:
        if t <= 0.0 or t >= self.duration:
            return np.zeros(1)
        return np.array([math.copysign(self.speed, self.goal - self.start)])


def wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def check_joints(values: dict[str, float], limits: dict[str, JointLimits], allowed: Sequence[str],
                 where: str) -> None:
    """Every joint known and allowed, every value a number inside its joint's limits."""
    for name, value in values.items():
        if name not in allowed:
            close = difflib.get_close_matches(name, list(allowed), n=2)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise GoalError(f"{where}: unknown joint '{name}'{hint}")
        if not math.isfinite(value):
            raise GoalError(f"{where}: {name} is not a number ({value})")
        limit = limits[name]
        if not limit.continuous and not limit.lower <= value <= limit.upper:
            raise GoalError(f"{where}: {name} = {value:.4g} {unit(name)} is outside its "
                            f"limits [{limit.lower:.4g}, {limit.upper:.4g}]")


def key_frame_matrix(key_frames: Sequence[tuple[float, dict[str, float]]], current: dict[str, float],
                     limits: dict[str, JointLimits],
                     allowed: Sequence[str]) -> tuple[list[str], list[float], np.ndarray]:
    """Key frames (time, {joint: value}) as (names, times, (K, n) positions), checked.

    A joint a key frame leaves out keeps the value of the key frame before (or where it is
    now); continuous joints take the short way round from one key frame to the next.
    """
    if not key_frames:
        raise GoalError("the goal has no key frames")
    names: list[str] = []
    last_time = 0.0
    for index, (time_from_start, values) in enumerate(key_frames):
        if not math.isfinite(time_from_start) or time_from_start <= last_time:
            before = "the start (0 s)" if index == 0 else f"key frame {index} ({last_time:g} s)"
            raise GoalError(f"key frame {index + 1}: time_from_start {time_from_start:g} s must be after {before}")
        check_joints(values, limits, allowed, f"key frame {index + 1}")
        names.extend(name for name in values if name not in names)
        last_time = time_from_start
    previous = {name: current[name] for name in names}
    rows = []
    for _, values in key_frames:
        for name in names:
            value = values.get(name, previous[name])
            previous[name] = previous[name] + wrap(value - previous[name]) if limits[name].continuous else value
        rows.append([previous[name] for name in names])
    return names, [float(t) for t, _ in key_frames], np.array(rows)


def unit(joint: str) -> str:
    return "m" if joint == TORSO_JOINT else "rad"


def segment_time(delta: np.ndarray, max_velocity: np.ndarray, speed_fraction: float, minimum: float) -> float:
    """Duration of a zero-velocity-ended cubic move whose peak speed is `speed_fraction` of the limits."""
    peak_over_mean = 1.5  # a cubic with zero end velocities peaks at 1.5x its mean speed
    need = float(np.max(np.abs(delta) / (speed_fraction * max_velocity))) * peak_over_mean
    return max(need, minimum)
