"""Cartesian actions: arm/velocity_priority (a schedule of waypoints) and arm/position_priority (a line).

Both drive the gripper's tool frame by differential IK on the Pinocchio model (`ArmIk`) and
stream the joint setpoints with their velocities to the effort-bounded servos.

- Velocity priority keeps time: the setpoint moves from waypoint to waypoint at the
  scheduled times whatever the arm does (time as the controller lives it: VP_MAX_STEP_S),
  re-expressed each period in the goal's frame as it is now (a face or task frame that
  moves retargets the motion). A waypoint the tool frame does not come within tolerance of
  around its time is skipped and reported. The setpoint never leads the measured arm by
  more than LEAD_RAD per joint and the effort is capped (12 N m by default), so pushing on
  a drawer or switch stays gentle.
- Position priority keeps the path: one straight line, frozen in `odom` at the start (so a
  goal in a gripper frame is a relative move, and the line stays put in the room). Its
  setpoint only advances while the tool frame keeps up (within LAG_M / LAG_RAD), so when
  something resists, the arm pushes with up to max_effort and the move takes longer, until
  the goal is within tolerance or the timeout.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from lcmtypes import (
    arm_waypoints_result_t,
    position_priority_feedback_t,
    position_priority_goal_t,
    position_priority_result_t,
    velocity_priority_feedback_t,
    velocity_priority_goal_t,
    velocity_priority_result_t,
)
from pr2_description import ARM_JOINTS, BASE_FRAME, SIDES
from rosco.frames import Transform
from services.arm.kinematics import ArmIk
from services.arm.motion import COMMAND_HZ, GoalFailed
from services.arm.poses import pose_transform, se3, transform
from services.arm.robot import ArmRobot
from services.arm.trajectory import GoalError

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle

ODOM_FRAME = "odom"
LEAD_RAD = 0.1                      # velocity priority: setpoint within this of the measured joints
PUSH_LEAD_RAD = 0.3                 # position priority: a safety net only; the line gating bounds it
VP_DEFAULT_EFFORT = 12.0            # N m
VP_POSITION_TOLERANCE, VP_ANGLE_TOLERANCE = 0.02, 0.15
VP_FINAL_WINDOW_S = 0.5             # the last waypoint may be reached this long after its time
PP_LINEAR_SPEED, PP_ANGULAR_SPEED = 0.05, 0.3
PP_POSITION_TOLERANCE, PP_ANGLE_TOLERANCE = 0.005, 0.05
PP_RAMP_S = 0.3                     # speed ramps at both ends of the line
LAG_M, LAG_RAD = 0.02, 0.2          # the line setpoint waits while the tool frame lags this much
SETTLED_RAD_S = 0.05                # position priority ends with every arm joint slower than this
# Most time one control period may advance. This process is not real-time: when the machine
# stalls it, velocity priority's schedule counts at most VP_MAX_STEP_S of the stall (a stalled
# controller is not an obstruction), and position priority advances a short step only, so
# the joint setpoints never jump and the tool frame stays on the line, just later.
VP_MAX_STEP_S = 0.1
PP_MAX_STEP_S = 0.02


def interpolate(a: Transform, b: Transform, u: float) -> Transform:
    """a -> b by u in [0, 1]: straight line, constant-axis rotation."""
    delta = (a.rotation.inv() * b.rotation).as_rotvec()
    return Transform(a.translation + u * (b.translation - a.translation),
                     a.rotation * Rotation.from_rotvec(u * delta))


def twist_between(a: Transform, b: Transform, duration: float) -> np.ndarray:
    """(6,) constant linear and angular velocity taking a to b in `duration`, in a's parent axes."""
    rotvec = (a.rotation.inv() * b.rotation).as_rotvec()
    return np.concatenate([b.translation - a.translation, a.rotation.apply(rotvec)]) / duration


def in_axes(frame: Transform, twist: np.ndarray) -> np.ndarray:
    """A twist given in `frame`'s axes, in the axes of its parent."""
    return np.concatenate([frame.rotation.apply(twist[:3]), frame.rotation.apply(twist[3:])])


def angle_between(a: Rotation, b: Rotation) -> float:
    return float((a.inv() * b).magnitude())


def distance_to_segment(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    length2 = float(ab @ ab)
    u = 0.0 if length2 == 0 else float(np.clip((point - a) @ ab / length2, 0.0, 1.0))
    return float(np.linalg.norm(point - (a + u * ab)))


def _non_negative(**values: float) -> None:
    for name, value in values.items():
        if not math.isfinite(value) or value < 0:
            raise GoalError(f"{name} must be a number >= 0 (0: the default), got {value:g}")


def _others(robot: ArmRobot, joints: Sequence[str]) -> dict[str, float]:
    """Every measured joint except `joints`: the rest of the robot as the IK sees it."""
    return {n: v for n, v in robot.joints.position.items() if n not in joints}


# ---- arm/velocity_priority ------------------------------------------------------------

def validate_velocity_priority(robot: ArmRobot, goal: velocity_priority_goal_t) -> str | None:
    _non_negative(max_effort=goal.max_effort, position_tolerance=goal.position_tolerance,
                  angle_tolerance=goal.angle_tolerance)
    if not goal.arms:
        return "the goal has no waypoints: give at least one arm with one waypoint"
    sides = [entry.arm for entry in goal.arms]
    for side in sides:
        if side not in SIDES:
            return f"unknown arm '{side}': use 'left' or 'right'"
    if len(set(sides)) != len(sides):
        return "each arm may appear only once; put all of an arm's waypoints in one entry"
    robot.base_from(goal.frame)
    joints = [n for side in sides for n in ARM_JOINTS[side]]
    if robot.kin.moves_with(goal.frame, joints):
        return (f"frame '{goal.frame}' moves with the arm being moved, so the waypoints would run away "
                f"from it; freeze it first (a frozen frame) or use position priority")
    for entry in goal.arms:
        if not entry.waypoints:
            return f"the {entry.arm} arm has no waypoints"
        last = 0.0
        for index, waypoint in enumerate(entry.waypoints):
            if not math.isfinite(waypoint.time_from_start) or waypoint.time_from_start <= last:
                return (f"{entry.arm} arm, waypoint {index + 1}: time_from_start {waypoint.time_from_start:g} s "
                        f"must be after {last:g} s")
            pose_transform(waypoint.pose, f"{entry.arm} arm, waypoint {index + 1}")
            last = waypoint.time_from_start
    return None


def tracks(ik: ArmIk, others: dict[str, float], start: pin.SE3, goal: pin.SE3, duration: float,
           tolerance: tuple[float, float]) -> bool:
    """Whether resolved-rate steps on the model carry the tool frame from start to goal along the
    straight line in `duration` (to within tolerance), or stall on a joint limit."""
    trial = ArmIk(ik.kin, ik.side, ik.theta, ik.posture)
    a, b = transform(start), transform(goal)
    dt = 1.0 / COMMAND_HZ
    for k in range(1, int(math.ceil(duration / dt)) + 1):
        u = min(1.0, k * dt / duration)
        trial.step(others, se3(interpolate(a, b, u)), twist_between(a, b, duration) if u < 1 else np.zeros(6), dt)
    error = pin.log6(trial.tool_pose(others).actInv(goal)).vector
    return bool(np.linalg.norm(error[:3]) <= tolerance[0] and np.linalg.norm(error[3:]) <= tolerance[1])


class _Schedule:
    """One arm's waypoints in the goal frame, from where its tool frame starts.

    The way to the first waypoint is a straight line when resolved-rate steps can follow it.
    When they would stall on a joint limit (the arm has to turn over to get there), it is a
    smooth move in joint space to a solution found by `ArmIk.solve`. From there the
    waypoints are tracked in Cartesian space, with that solution as the posture.
    """

    def __init__(self, side: str, ik: ArmIk, start: Transform, waypoints) -> None:
        self.side, self.ik = side, ik
        self.times = [0.0] + [w.time_from_start for w in waypoints]
        self.poses = [start] + [pose_transform(w.pose, side) for w in waypoints]
        self.reached = [False] * len(waypoints)
        self.error = (math.inf, math.inf)
        self.approach: tuple[np.ndarray, np.ndarray] | None = None  # joint-space start and goal

    def plan_approach(self, others: dict[str, float], base_from_frame: Transform,
                      tolerance: tuple[float, float]) -> None:
        start, first = (se3(base_from_frame * pose) for pose in self.poses[:2])
        if tracks(self.ik, others, start, first, self.times[1], tolerance):
            return
        solution = self.ik.solve(others, first)
        if solution is not None:
            self.approach = (self.ik.theta.copy(), solution)
            self.ik.posture = solution.copy()

    def approach_setpoint(self, t: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Joint setpoint and velocity while the joint-space approach runs (smoothstep in time)."""
        if self.approach is None or t >= self.times[1]:
            return None
        u = t / self.times[1]
        begin, end = self.approach
        return begin + (3 * u ** 2 - 2 * u ** 3) * (end - begin), (6 * u - 6 * u ** 2) / self.times[1] * (end - begin)

    @property
    def end(self) -> float:
        return self.times[-1]

    def setpoint(self, t: float) -> tuple[Transform, np.ndarray, int]:
        """Pose and twist (goal-frame axes) at t, and the index of the waypoint ahead."""
        if t >= self.end:
            return self.poses[-1], np.zeros(6), len(self.reached) - 1
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        t0, t1 = self.times[k], self.times[k + 1]
        a, b = self.poses[k], self.poses[k + 1]
        return interpolate(a, b, (t - t0) / (t1 - t0)), twist_between(a, b, t1 - t0), k

    def window(self, i: int) -> tuple[float, float]:
        """When waypoint i (0-based) counts as reached: from mid-way before it to mid-way after
        (the last one: until the goal ends)."""
        t = self.times[i + 1]
        after = math.inf if i + 1 == len(self.reached) else (t + self.times[i + 2]) / 2
        return (self.times[i] + t) / 2, after

    def observe(self, t: float, tool: Transform, tolerance: tuple[float, float]) -> None:
        for i in range(len(self.reached)):
            start, stop = self.window(i)
            if not self.reached[i] and start <= t <= stop:
                target = self.poses[i + 1]
                self.reached[i] = (np.linalg.norm(tool.translation - target.translation) <= tolerance[0]
                                   and angle_between(tool.rotation, target.rotation) <= tolerance[1])
        last = self.poses[-1]
        self.error = (float(np.linalg.norm(tool.translation - last.translation)),
                      angle_between(tool.rotation, last.rotation))

    def result(self) -> arm_waypoints_result_t:
        msg = arm_waypoints_result_t()
        msg.arm = self.side
        msg.reached = sum(self.reached)
        msg.skipped = [i for i, ok in enumerate(self.reached) if not ok]
        msg.n_skipped = len(msg.skipped)
        msg.position_error, msg.angle_error = self.error
        return msg


def execute_velocity_priority(robot: ArmRobot, handle: "ServerGoalHandle") -> velocity_priority_result_t:
    goal: velocity_priority_goal_t = handle.goal
    effort = goal.max_effort or VP_DEFAULT_EFFORT
    tolerance = (goal.position_tolerance or VP_POSITION_TOLERANCE, goal.angle_tolerance or VP_ANGLE_TOLERANCE)
    joints = [n for entry in goal.arms for n in ARM_JOINTS[entry.arm]]
    with robot.motion(handle, joints, "arm/velocity_priority") as motion:
        frame_from_base = motion.base_from(goal.frame).inverse()
        others = _others(robot, joints)
        schedules = []
        for entry in goal.arms:
            ik = ArmIk(robot.kin, entry.arm, robot.positions(ARM_JOINTS[entry.arm]))
            start = frame_from_base * transform(ik.tool_pose(others))
            schedule = _Schedule(entry.arm, ik, start, entry.waypoints)
            schedule.plan_approach(others, frame_from_base.inverse(), tolerance)
            schedules.append(schedule)
        end = max(s.end for s in schedules)
        t = 0.0  # schedule time
        last = robot.clock.now()
        rate = robot.clock.rate(COMMAND_HZ)
        while True:
            motion.check()
            now = robot.clock.now()
            dt, last = min(now - last, VP_MAX_STEP_S) or 1.0 / COMMAND_HZ, now
            t += dt
            base_from_frame = motion.base_from(goal.frame)
            others = _others(robot, joints)
            positions, velocities, heading, lag = [], [], [], []
            for schedule in schedules:
                pose, twist, ahead = schedule.setpoint(t)
                target = base_from_frame * pose
                ik = schedule.ik
                approach = schedule.approach_setpoint(t)
                if approach is not None:
                    ik.theta, velocity = approach
                else:
                    velocity = ik.step(others, se3(target), in_axes(base_from_frame, twist), dt)
                measured = robot.positions(ik.joints)
                ik.limit_lead(measured, LEAD_RAD)
                tool = transform(ik.tool_pose(others, measured))
                schedule.observe(t, base_from_frame.inverse() * tool, tolerance)
                positions.extend(ik.theta)
                velocities.extend(velocity)
                heading.append(ahead)
                lag.append(float(np.linalg.norm(tool.translation - target.translation)))
            motion.command(joints, np.array(positions), np.array(velocities), effort)
            if motion.feedback_due():
                feedback = velocity_priority_feedback_t()
                feedback.time_from_start, feedback.n = t, len(schedules)
                feedback.arm = [s.side for s in schedules]
                feedback.waypoint, feedback.position_error = heading, lag
                handle.publish_feedback(feedback)
            finished = all(t >= s.end and s.error[0] <= tolerance[0] and s.error[1] <= tolerance[1]
                           for s in schedules)
            if finished or t >= end + VP_FINAL_WINDOW_S:
                break
            motion.sleep(rate)
    result = velocity_priority_result_t()
    result.arms = [s.result() for s in schedules]
    result.n = len(result.arms)
    return result


# ---- arm/position_priority -------------------------------------------------------------

def validate_position_priority(robot: ArmRobot, goal: position_priority_goal_t) -> str | None:
    if goal.arm not in SIDES:
        return f"unknown arm '{goal.arm}': use 'left' or 'right'"
    _non_negative(linear_speed=goal.linear_speed, angular_speed=goal.angular_speed, max_effort=goal.max_effort,
                  timeout=goal.timeout, position_tolerance=goal.position_tolerance,
                  angle_tolerance=goal.angle_tolerance)
    pose_transform(goal.pose, "goal")
    robot.base_from(goal.frame)
    return None


class _Line:
    """The straight line from start to goal (in the anchor frame) with a trapezoidal speed profile."""

    def __init__(self, start: Transform, goal: Transform, linear_speed: float, angular_speed: float) -> None:
        self.start, self.goal = start, goal
        self.length = float(np.linalg.norm(goal.translation - start.translation))
        self.angle = angle_between(start.rotation, goal.rotation)
        self.nominal = max(self.length / linear_speed, self.angle / angular_speed, 1.0 / COMMAND_HZ)
        self.ramp = min(PP_RAMP_S, self.nominal)
        self.duration = self.nominal + self.ramp
        self._twist = twist_between(start, goal, 1.0)  # per unit of s

    def progress(self, tau: float) -> tuple[float, float]:
        """s in [0, 1] and ds/dτ at path time τ."""
        c, ramp, total = 1.0 / self.nominal, self.ramp, self.duration
        if tau <= 0:
            return 0.0, 0.0
        if tau < ramp:
            return c * tau * tau / (2 * ramp), c * tau / ramp
        if tau <= self.nominal:
            return c * (tau - ramp / 2), c
        if tau < total:
            return 1.0 - c * (total - tau) ** 2 / (2 * ramp), c * (total - tau) / ramp
        return 1.0, 0.0

    def at(self, tau: float) -> tuple[Transform, np.ndarray, float]:
        s, rate = self.progress(tau)
        return interpolate(self.start, self.goal, s), self._twist * rate, s


def execute_position_priority(robot: ArmRobot, handle: "ServerGoalHandle") -> position_priority_result_t:
    goal: position_priority_goal_t = handle.goal
    side, joints = goal.arm, ARM_JOINTS[goal.arm]
    tolerance = (goal.position_tolerance or PP_POSITION_TOLERANCE, goal.angle_tolerance or PP_ANGLE_TOLERANCE)
    with robot.motion(handle, joints, "arm/position_priority") as motion:
        # Frozen where it is now: a gripper frame would otherwise move with the gripper.
        anchor = ODOM_FRAME if ODOM_FRAME in robot.tf.frames() else BASE_FRAME
        anchor_from_base = motion.base_from(anchor).inverse()
        goal_pose = anchor_from_base * motion.base_from(goal.frame) * pose_transform(goal.pose, "goal")
        others = _others(robot, joints)
        ik = ArmIk(robot.kin, side, robot.positions(joints))
        line = _Line(anchor_from_base * transform(ik.tool_pose(others)), goal_pose,
                     goal.linear_speed or PP_LINEAR_SPEED, goal.angular_speed or PP_ANGULAR_SPEED)
        timeout = goal.timeout or 3.0 * line.duration + 5.0
        tau, max_line_error = 0.0, 0.0
        t0 = last = robot.clock.now()
        rate = robot.clock.rate(COMMAND_HZ)
        while True:
            motion.check()
            now = robot.clock.now()
            dt, last = min(now - last, PP_MAX_STEP_S) or 1.0 / COMMAND_HZ, now
            base_from_anchor = motion.base_from(anchor)
            others = _others(robot, joints)
            measured = robot.positions(joints)
            tool = base_from_anchor.inverse() * transform(ik.tool_pose(others, measured))
            setpoint, _, _ = line.at(tau)
            keeping_up = (np.linalg.norm(tool.translation - setpoint.translation) < LAG_M
                          and angle_between(tool.rotation, setpoint.rotation) < LAG_RAD)
            if keeping_up:
                tau = min(tau + dt, line.duration)
            setpoint, twist, s = line.at(tau)
            if not keeping_up:
                twist = np.zeros(6)  # pushing: hold the setpoint until the arm catches up
            velocity = ik.step(others, se3(base_from_anchor * setpoint), in_axes(base_from_anchor, twist), dt)
            ik.limit_lead(measured, PUSH_LEAD_RAD)
            motion.command(joints, ik.theta, velocity, goal.max_effort)
            max_line_error = max(max_line_error, distance_to_segment(tool.translation, line.start.translation,
                                                                     line.goal.translation))
            distance = float(np.linalg.norm(tool.translation - goal_pose.translation))
            angle = angle_between(tool.rotation, goal_pose.rotation)
            elapsed = now - t0
            at_rest = max(abs(robot.joints.velocity[n]) for n in joints) < SETTLED_RAD_S
            if tau >= line.duration and distance <= tolerance[0] and angle <= tolerance[1] and at_rest:
                break  # there and at rest: the next motion starts from where the arm really is
            if elapsed > timeout:
                raise GoalFailed(f"the {side} tool frame is still {distance * 100:.1f} cm and "
                                 f"{math.degrees(angle):.1f} deg from the goal after {timeout:.1f} s "
                                 f"(blocked, or out of reach?)",
                                 _pp_result(distance, angle, elapsed, line, max_line_error))
            if motion.feedback_due():
                feedback = position_priority_feedback_t()
                feedback.progress, feedback.distance_remaining = s, distance
                feedback.angle_remaining, feedback.elapsed = angle, elapsed
                handle.publish_feedback(feedback)
            motion.sleep(rate)
    return _pp_result(distance, angle, elapsed, line, max_line_error)


def _pp_result(distance: float, angle: float, elapsed: float, line: _Line,
               max_line_error: float) -> position_priority_result_t:
    result = position_priority_result_t()
    result.position_error, result.angle_error, result.duration = distance, angle, elapsed
    result.nominal_duration, result.max_line_error = line.duration, max_line_error
    return result
