"""Joint-space paths through key frames, and the checks that refuse impossible ones.

Key frames are joined by piecewise cubic Hermite splines with shape-preserving (PCHIP) knot
velocities and zero velocity at both ends: every key frame is passed exactly and no joint
overshoots between two key frames, so a path whose key frames are inside the joint limits
stays inside them, and a joint that keeps its value between key frames really holds still.
With `stop_at_key_frames` every knot velocity is zero, so each segment is a straight line in
joint space (what a collision-checked path needs).
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

from pr2_description import TORSO_JOINT, JointLimits

SAMPLES_PER_SEGMENT = 40


class GoalError(ValueError):
    """A goal that cannot be run as given; the message names the key frame and joint."""


class Path(Protocol):
    names: list[str]
    duration: float

    def position(self, t: float) -> np.ndarray: ...

    def velocity(self, t: float) -> np.ndarray: ...


@dataclass
class SplinePath:
    """Positions and velocities of `names` over [0, duration]; held at the ends outside it."""

    names: list[str]
    knot_times: np.ndarray        # (K + 1,), 0 first: the start
    knots: np.ndarray             # (K + 1, n)
    spline: CubicHermiteSpline

    @property
    def duration(self) -> float:
        return float(self.knot_times[-1])

    def position(self, t: float) -> np.ndarray:
        return self.spline(min(max(t, 0.0), self.duration))

    def velocity(self, t: float) -> np.ndarray:
        if t <= 0.0 or t >= self.duration:
            return np.zeros(len(self.names))
        return self.spline(t, 1)

    def key_frame_at(self, t: float) -> int:
        """Index (0-based, start excluded) of the key frame being approached at t."""
        return int(min(np.searchsorted(self.knot_times[1:], t, side="left"), len(self.knot_times) - 2))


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


def spline_path(names: list[str], start: np.ndarray, times: Sequence[float], positions: np.ndarray,
                stop_at_key_frames: bool = False) -> SplinePath:
    """Path from `start` (t = 0) through key frames `positions` (K, n) at `times` (K,)."""
    knot_times = np.concatenate([[0.0], np.asarray(times, dtype=float)])
    knots = np.vstack([start, positions])
    if stop_at_key_frames or len(knot_times) == 2:
        slopes = np.zeros_like(knots)
    else:
        slopes = PchipInterpolator(knot_times, knots, axis=0).derivative()(knot_times)
        slopes[0] = slopes[-1] = 0.0
    return SplinePath(names, knot_times, knots, CubicHermiteSpline(knot_times, knots, slopes, axis=0))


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
            before = "the start (0 s)" if index == 0 else f"key frame {index - 1} ({last_time:g} s)"
            raise GoalError(f"key frame {index}: time_from_start {time_from_start:g} s must be after {before}")
        check_joints(values, limits, allowed, f"key frame {index}")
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


def velocity_problem(path: SplinePath, limits: dict[str, JointLimits]) -> str | None:
    """None, or which key frame asks a joint to move faster than its velocity limit."""
    for k in range(len(path.knot_times) - 1):
        t0, t1 = path.knot_times[k], path.knot_times[k + 1]
        ts = np.linspace(t0, t1, SAMPLES_PER_SEGMENT)
        speeds = np.abs(path.spline(ts, 1))
        for j, name in enumerate(path.names):
            limit = limits[name].velocity
            peak = float(speeds[:, j].max())
            if peak > limit * (1.0 + 1e-6):
                return (f"key frame {k}: {name} would need {peak:.3g} {unit(name)}/s "
                        f"to get there at {t1:g} s, over its limit of {limit:.3g}; allow at least "
                        f"{(t1 - t0) * peak / limit:.2f} s for that move")
    return None


def unit(joint: str) -> str:
    return "m" if joint == TORSO_JOINT else "rad"


def segment_time(delta: np.ndarray, max_velocity: np.ndarray, speed_fraction: float, minimum: float) -> float:
    """Duration of a zero-velocity-ended cubic move whose peak speed is `speed_fraction` of the limits."""
    peak_over_mean = 1.5  # a cubic with zero end velocities peaks at 1.5x its mean speed
    need = float(np.max(np.abs(delta) / (speed_fraction * max_velocity))) * peak_over_mean
    return max(need, minimum)
