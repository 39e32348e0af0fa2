"""arm/look_at: point the head camera's optical axis (+z of its optical frame) at a point.

The camera sits off the pan and tilt axes, so the angles are solved numerically on the
Pinocchio model (bounded least squares over pan and tilt; residual: the target's direction
in the optical frame off its z axis), then reached by a short head trajectory. The target
is frozen in base_footprint at the goal's start.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import least_squares

from lcmtypes import head_result_t, look_at_goal_t
from pr2_description import HEAD_CAMERA_FRAME, HEAD_JOINTS
from services.arm.motion import GoalFailed
from services.arm.playback import follow, head_result, stage_feedback
from services.arm.robot import ArmRobot
from services.arm.trajectory import GoalError, key_frame_path, timing_problem

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle
    from services.arm.kinematics import Kinematics

HEAD_SPEED = 1.0          # rad/s of the default duration
MIN_DURATION_S = 0.5
MIN_RANGE_M = 0.1         # closer than this to the camera, there is no direction to look in
POINTING_TOLERANCE = math.radians(2.0)


def solve(kin: "Kinematics", positions: dict[str, float], target: np.ndarray) -> tuple[np.ndarray, float]:
    """(pan, tilt) pointing the optical axis at `target` (base_footprint), and the angle left over."""
    data = kin.new_data()
    limits = [kin.limits[n] for n in HEAD_JOINTS]

    def direction(angles: np.ndarray) -> np.ndarray:
        q = kin.configuration({**positions, **dict(zip(HEAD_JOINTS, angles))})
        camera = kin.frame_pose(data, q, HEAD_CAMERA_FRAME)
        d = camera.rotation.T @ (target - camera.translation)
        return d / np.linalg.norm(d)

    def residual(angles: np.ndarray) -> np.ndarray:
        d = direction(angles)
        return np.array([d[0], d[1], 1.0 - d[2]])

    lower, upper = np.array([l.lower for l in limits]), np.array([l.upper for l in limits])
    start = np.clip([positions[n] for n in HEAD_JOINTS], lower, upper)
    # Solved over the angles' distance from their lower limits: least_squares' first trust
    # radius is the norm of the start, so a head resting at 1e-9 rad never moved (regression test).
    fit = least_squares(lambda offset: residual(lower + offset), start - lower, bounds=(0.0, upper - lower))
    angles = lower + fit.x
    return angles, pointing_error(direction(angles))


def pointing_error(direction_in_camera: np.ndarray) -> float:
    return float(math.acos(np.clip(direction_in_camera[2], -1.0, 1.0)))


def _target(robot: ArmRobot, goal: look_at_goal_t) -> np.ndarray:
    point = np.array(goal.point, dtype=float)
    if not np.all(np.isfinite(point)):
        raise GoalError(f"point {tuple(goal.point)} has a non-finite number")
    return robot.base_from(goal.frame).apply(point)


def validate(robot: ArmRobot, goal: look_at_goal_t) -> str | None:
    """The goal's own numbers; its frame is looked up when it runs, which may wait for it: a frame
    another process has just published (a run's task frame) may not have reached this one yet."""
    if not math.isfinite(goal.duration) or goal.duration < 0:
        return f"duration must be >= 0 s (0: from a {HEAD_SPEED:g} rad/s head speed), got {goal.duration:g}"
    if not all(math.isfinite(v) for v in goal.point):
        return f"point {tuple(goal.point)} has a non-finite number"
    return None


def measured_pointing_error(robot: ArmRobot, target: np.ndarray) -> float:
    kin = robot.kin
    camera = kin.frame_pose(kin.new_data(), kin.configuration(dict(robot.joints.position)), HEAD_CAMERA_FRAME)
    d = camera.rotation.T @ (target - camera.translation)
    return pointing_error(d / np.linalg.norm(d))


def execute(robot: ArmRobot, handle: "ServerGoalHandle") -> head_result_t:
    goal: look_at_goal_t = handle.goal
    target = _target(robot, goal)
    positions = dict(robot.joints.position)
    kin = robot.kin
    camera = kin.frame_pose(kin.new_data(), kin.configuration(positions), HEAD_CAMERA_FRAME)
    if np.linalg.norm(target - camera.translation) < MIN_RANGE_M:
        raise GoalFailed(f"the point is {np.linalg.norm(target - camera.translation) * 100:.0f} cm from the "
                         f"camera: too close to look at")
    angles, left_over = solve(robot.kin, positions, target)
    if left_over > POINTING_TOLERANCE:
        raise GoalFailed(f"the head cannot point at it: {math.degrees(left_over):.1f} deg off at the "
                         f"pan/tilt limits")
    start = robot.positions(HEAD_JOINTS)
    duration = goal.duration or max(MIN_DURATION_S, float(np.max(np.abs(angles - start))) / HEAD_SPEED)
    path = key_frame_path(HEAD_JOINTS, start, [duration], angles[None, :], robot.kin.limits)
    problem = timing_problem(path)
    if problem and goal.duration:     # a duration of its own choosing takes what the head needs
        raise GoalFailed(f"duration {duration:g} s is too short: {problem}")
    with robot.motion(handle, HEAD_JOINTS, "arm/look_at") as motion:
        error, reached = follow(motion, path, on_feedback=stage_feedback(handle, motion, path, "head"))
    return head_result(robot, error, reached, measured_pointing_error(robot, target))
