"""Joint-space actions: arm/joint_trajectory, arm/spine, arm/move_head, and the loop that plays a path.

`follow` streams a path's setpoints (position + velocity feed-forward) to the servos at
COMMAND_HZ of sim time, watches the tracking error (a joint that stays far from its setpoint
and does not move is stuck), and after the path's end waits up to `settle_s` for every
joint to come within tolerance. Path time follows the clock but never advances more than
MAX_STEP_S per period: this process is not real-time, and when the machine stalls it the
arm pauses and resumes rather than lunging.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from lcmtypes import (
    head_result_t,
    joint_trajectory_feedback_t,
    joint_trajectory_result_t,
    move_head_goal_t,
    spine_goal_t,
    spine_result_t,
)
from pr2_description import ARM_JOINTS, HEAD_JOINTS, TORSO_JOINT
from services.arm.motion import GoalFailed
from services.arm.playback import SETTLE_S, follow, head_result, stage_feedback
from services.arm.robot import ArmRobot
from services.arm.trajectory import (
    GoalError,
    RampPath,
    KeyFramePath,
    key_frame_matrix,
    key_frame_path,
    timing_problem,
)

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle

SERVOED_JOINTS = [*ARM_JOINTS["left"], *ARM_JOINTS["right"], TORSO_JOINT, *HEAD_JOINTS]
SPINE_SPEED_FRACTION = 0.98                    # of the torso's 0.013 m/s: at the limit


def _max_effort(value: float) -> str | None:
    return None if value >= 0 else f"max_effort must be >= 0 N m (0: each joint's limit), got {value:g}"


# ---- arm/joint_trajectory ---------------------------------------------------------

def _trajectory(robot: ArmRobot, goal) -> KeyFramePath:
    frames = [(kf.time_from_start, dict(zip(kf.name, kf.position))) for kf in goal.key_frames]
    for index, kf in enumerate(goal.key_frames):
        if len(set(kf.name)) != len(kf.name):
            raise GoalError(f"key frame {index + 1} names a joint twice")
    current = dict(robot.joints.position)
    names, times, positions = key_frame_matrix(frames, current, robot.kin.limits, SERVOED_JOINTS)
    path = key_frame_path(names, np.array([current[n] for n in names]), times, positions, robot.kin.limits)
    problem = timing_problem(path)
    if problem:
        raise GoalError(problem)
    return path


def validate_joint_trajectory(robot: ArmRobot, goal) -> str | None:
    _trajectory(robot, goal)
    return _max_effort(goal.max_effort)


def execute_joint_trajectory(robot: ArmRobot, handle: "ServerGoalHandle") -> joint_trajectory_result_t:
    path = _trajectory(robot, handle.goal)  # again: from where the joints are now

    def feedback(t: float, tracking: np.ndarray) -> None:
        msg = joint_trajectory_feedback_t()
        msg.time_from_start, msg.duration = t, path.duration
        msg.key_frame, msg.max_error = path.key_frame_at(t), float(tracking.max())
        handle.publish_feedback(msg)

    with robot.motion(handle, path.names, "arm/joint_trajectory") as motion:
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

def validate_spine(robot: ArmRobot, goal: spine_goal_t) -> str | None:
    limit = robot.kin.limits[TORSO_JOINT]
    if not limit.lower <= goal.height <= limit.upper:
        return f"spine height {goal.height:g} m is outside {limit.lower:g}..{limit.upper:g} m"
    return None


def execute_spine(robot: ArmRobot, handle: "ServerGoalHandle") -> spine_result_t:
    speed = robot.kin.limits[TORSO_JOINT].velocity * SPINE_SPEED_FRACTION
    path = RampPath([TORSO_JOINT], float(robot.positions([TORSO_JOINT])[0]), handle.goal.height, speed)
    with robot.motion(handle, path.names, "arm/spine") as motion:
        _, reached = follow(motion, path, on_feedback=stage_feedback(handle, motion, path, "torso"))
    result = spine_result_t()
    result.height = float(robot.positions([TORSO_JOINT])[0])
    result.error = handle.goal.height - result.height
    if not reached:
        raise GoalFailed(f"the torso stopped at {result.height:.3f} m, {result.error * 1000:+.0f} mm from "
                         f"{handle.goal.height:g} m", result)
    return result


# ---- arm/move_head ------------------------------------------------------------------

def _head_path(robot: ArmRobot, goal: move_head_goal_t) -> KeyFramePath:
    frames = [(kf.time_from_start, dict(zip(HEAD_JOINTS, (kf.pan, kf.tilt)))) for kf in goal.key_frames]
    current = dict(robot.joints.position)
    names, times, positions = key_frame_matrix(frames, current, robot.kin.limits, HEAD_JOINTS)
    path = key_frame_path(names, np.array([current[n] for n in names]), times, positions, robot.kin.limits)
    problem = timing_problem(path)
    if problem:
        raise GoalError(problem)
    return path


def validate_move_head(robot: ArmRobot, goal: move_head_goal_t) -> str | None:
    _head_path(robot, goal)
    return None


def execute_move_head(robot: ArmRobot, handle: "ServerGoalHandle") -> head_result_t:
    path = _head_path(robot, handle.goal)
    with robot.motion(handle, HEAD_JOINTS, "arm/move_head") as motion:
        error, reached = follow(motion, path, on_feedback=stage_feedback(handle, motion, path, "head"))
    return head_result(robot, error, reached)
