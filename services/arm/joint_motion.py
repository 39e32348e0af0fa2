"""Joint-space actions: arm/joint_trajectory, arm/spine, arm/move_head, and the loop that plays a path.

`follow` streams a path's setpoints (position + velocity feed-forward) to the servos at
COMMAND_HZ of sim time, watches the tracking error (a joint that stays far from its setpoint
and does not move is stuck), and after the path's end waits up to `settle_s` for every
joint to come within tolerance. Path time follows the clock but never advances more than
MAX_STEP_S per period: this process is not real-time, and when the machine stalls it the
arm pauses and resumes rather than lunging.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from lcmtypes import (
    arm_motion_feedback_t,
    head_result_t,
    joint_trajectory_feedback_t,
    joint_trajectory_result_t,
    move_head_goal_t,
    spine_goal_t,
    spine_result_t,
)
from pr2_description import ARM_JOINTS, HEAD_JOINTS, TORSO_JOINT
from services.arm.motion import COMMAND_HZ, GoalFailed, Motion
from services.arm.trajectory import (
    GoalError,
    Path,
    RampPath,
    SplinePath,
    key_frame_matrix,
    spline_path,
    velocity_problem,
)

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle
    from services.arm.service import ArmService

SERVOED_JOINTS = [*ARM_JOINTS["left"], *ARM_JOINTS["right"], TORSO_JOINT, *HEAD_JOINTS]
GOAL_TOLERANCE = {"rad": 0.005, "m": 0.001}    # final |error| for "reached"
STUCK_ERROR = {"rad": 0.25, "m": 0.02}         # tracking error that, held STUCK_S, means stuck...
STUCK_PROGRESS = {"rad": 0.05, "m": 0.005}     # ...if the joint moved less than this meanwhile
STUCK_S = 0.5
STALL_S = 0.1                                  # sim: a gap this long in commands or joint states
MAX_STEP_S = 0.05                              # sim: most path time one control period may advance
SETTLE_S = 1.0
SPINE_SPEED_FRACTION = 0.98                    # of the torso's 0.013 m/s: at the limit


def _per_joint(names: list[str], table: dict[str, float]) -> np.ndarray:
    return np.array([table["m" if name == TORSO_JOINT else "rad"] for name in names])


def follow(motion: Motion, path: Path, *, max_effort: float = 0.0, settle_s: float = SETTLE_S,
           on_feedback: Callable[[float, np.ndarray], None] | None = None) -> tuple[np.ndarray, bool]:
    """Plays `path`; returns (final target - measured, reached within tolerance)."""
    service, names = motion.service, path.names
    tolerance, stuck_error = _per_joint(names, GOAL_TOLERANCE), _per_joint(names, STUCK_ERROR)
    stuck_progress = _per_joint(names, STUCK_PROGRESS)
    final = path.position(path.duration)
    t = 0.0                                  # path time
    last = service.clock.now()
    stuck_since: float | None = None
    stuck_from = np.zeros(len(names))
    settling_since: float | None = None
    rate = service.clock.rate(COMMAND_HZ)
    while True:
        motion.check()
        now = service.clock.now()
        # The path never jumps ahead: after a stalled period (a loaded machine) it resumes
        # where it was and takes longer, instead of lunging at full speed to catch up.
        t, last, gap = t + min(now - last, MAX_STEP_S), now, now - last
        setpoint = path.position(t)
        motion.command(names, setpoint, path.velocity(t), max_effort)
        measured = service.positions(names)
        tracking = np.abs(setpoint - measured)
        over = tracking > stuck_error
        # A stall of the loop or of the joint states restarts the window: the arm cannot
        # follow setpoints it was not sent, nor be seen doing so.
        stalled = gap > STALL_S or now - service.joints.stamp > STALL_S
        if not over.any() or stalled:
            stuck_since = None
        elif stuck_since is None:
            stuck_since, stuck_from = t, measured
        elif t - stuck_since >= STUCK_S:
            # Far behind and not moving: blocked. (Far behind but moving: just late.)
            blocked = over & (np.abs(measured - stuck_from) < stuck_progress)
            if blocked.any():
                worst = int(np.argmax(np.where(blocked, tracking / stuck_error, 0.0)))
                raise GoalFailed(f"{motion.label} is stuck: {names[worst]} stayed {tracking[worst]:.2f} "
                                 f"from its setpoint without moving for {STUCK_S:g} s (blocked?)")
            stuck_since, stuck_from = t, measured
        error = final - measured
        if t >= path.duration:
            settling_since = t if settling_since is None else settling_since
            reached = bool(np.all(np.abs(error) <= tolerance))
            if reached or t >= settling_since + settle_s:
                return error, reached
        if on_feedback is not None and motion.feedback_due():
            on_feedback(t, tracking)
        motion.sleep(rate)


def _max_effort(value: float) -> str | None:
    return None if value >= 0 else f"max_effort must be >= 0 N m (0: each joint's limit), got {value:g}"


# ---- arm/joint_trajectory ---------------------------------------------------------

def _trajectory(service: "ArmService", goal) -> SplinePath:
    frames = [(kf.time_from_start, dict(zip(kf.name, kf.position))) for kf in goal.key_frames]
    for index, kf in enumerate(goal.key_frames):
        if len(set(kf.name)) != len(kf.name):
            raise GoalError(f"key frame {index} names a joint twice")
    current = dict(service.joints.position)
    names, times, positions = key_frame_matrix(frames, current, service.kin.limits, SERVOED_JOINTS)
    path = spline_path(names, np.array([current[n] for n in names]), times, positions)
    problem = velocity_problem(path, service.kin.limits)
    if problem:
        raise GoalError(problem)
    return path


def validate_joint_trajectory(service: "ArmService", goal) -> str | None:
    _trajectory(service, goal)
    return _max_effort(goal.max_effort)


def execute_joint_trajectory(service: "ArmService", handle: "ServerGoalHandle") -> joint_trajectory_result_t:
    path = _trajectory(service, handle.goal)  # again: from where the joints are now

    def feedback(t: float, tracking: np.ndarray) -> None:
        msg = joint_trajectory_feedback_t()
        msg.time_from_start, msg.duration = t, path.duration
        msg.key_frame, msg.max_error = path.key_frame_at(t), float(tracking.max())
        handle.publish_feedback(msg)

    with service.motion(handle, path.names, "arm/joint_trajectory") as motion:
        error, reached = follow(motion, path, max_effort=handle.goal.max_effort, on_feedback=feedback)
    result = joint_trajectory_result_t()
    result.name, result.error, result.n = list(path.names), error.tolist(), len(path.names)
    result.max_error = float(np.max(np.abs(error)))
    if not reached:
        worst = int(np.argmax(np.abs(error)))
        raise GoalFailed(f"did not reach the last key frame: {path.names[worst]} is {error[worst]:+.3f} "
                         f"off after {SETTLE_S:g} s", result)
    return result


# ---- arm/spine ----------------------------------------------------------------------

def validate_spine(service: "ArmService", goal: spine_goal_t) -> str | None:
    limit = service.kin.limits[TORSO_JOINT]
    if not limit.lower <= goal.height <= limit.upper:
        return f"spine height {goal.height:g} m is outside {limit.lower:g}..{limit.upper:g} m"
    return None


def execute_spine(service: "ArmService", handle: "ServerGoalHandle") -> spine_result_t:
    speed = service.kin.limits[TORSO_JOINT].velocity * SPINE_SPEED_FRACTION
    path = RampPath([TORSO_JOINT], float(service.positions([TORSO_JOINT])[0]), handle.goal.height, speed)
    with service.motion(handle, path.names, "arm/spine") as motion:
        _, reached = follow(motion, path, on_feedback=stage_feedback(handle, motion, path, "torso"))
    result = spine_result_t()
    result.height = float(service.positions([TORSO_JOINT])[0])
    result.error = handle.goal.height - result.height
    if not reached:
        raise GoalFailed(f"the torso stopped at {result.height:.3f} m, {result.error * 1000:+.0f} mm from "
                         f"{handle.goal.height:g} m", result)
    return result


def stage_feedback(handle: "ServerGoalHandle", motion: Motion, path: Path,
                   stage: str) -> Callable[[float, np.ndarray], None]:
    """A `follow` feedback callback that reports `stage` and the progress along `path`."""
    def feedback(t: float, _tracking: np.ndarray) -> None:
        msg = arm_motion_feedback_t()
        msg.stage, msg.elapsed = stage, motion.elapsed()
        msg.progress = 1.0 if path.duration == 0 else min(1.0, t / path.duration)
        handle.publish_feedback(msg)
    return feedback


# ---- arm/move_head ------------------------------------------------------------------

def _head_path(service: "ArmService", goal: move_head_goal_t) -> SplinePath:
    frames = [(kf.time_from_start, dict(zip(HEAD_JOINTS, (kf.pan, kf.tilt)))) for kf in goal.key_frames]
    current = dict(service.joints.position)
    names, times, positions = key_frame_matrix(frames, current, service.kin.limits, HEAD_JOINTS)
    path = spline_path(names, np.array([current[n] for n in names]), times, positions)
    problem = velocity_problem(path, service.kin.limits)
    if problem:
        raise GoalError(problem)
    return path


def validate_move_head(service: "ArmService", goal: move_head_goal_t) -> str | None:
    _head_path(service, goal)
    return None


def execute_move_head(service: "ArmService", handle: "ServerGoalHandle") -> head_result_t:
    path = _head_path(service, handle.goal)
    with service.motion(handle, HEAD_JOINTS, "arm/move_head") as motion:
        error, reached = follow(motion, path, on_feedback=stage_feedback(handle, motion, path, "head"))
    return head_result(service, error, reached)


def head_result(service: "ArmService", error: np.ndarray, reached: bool,
                pointing_error: float = 0.0) -> head_result_t:
    """The head's result; raises GoalFailed (with it) when the head did not get there."""
    result = head_result_t()
    result.pan, result.tilt = (float(v) for v in service.positions(HEAD_JOINTS))
    result.pan_error, result.tilt_error = float(error[0]), float(error[1])
    result.pointing_error = pointing_error
    if not reached:
        raise GoalFailed(f"the head stopped {result.pan_error:+.3f} rad (pan), {result.tilt_error:+.3f} rad "
                         f"(tilt) from its goal", result)
    return result
