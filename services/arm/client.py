"""A small client for the arm service, for the executive, benchmarks and tests.

Every method builds the action's goal from plain Python values (SI units, radians) and
either waits for the goal (`wait=True`, the default: returns the finished handle, whose
`.status`, `.text` and `.result` say how it ended) or returns the running handle at once.

    arm = ArmClient(bus, clock)
    arm.tuck(left=False, right=False)
    arm.line_to("right", (0.1, 0, 0), frame="r_gripper_tool_frame")   # 10 cm forward
    arm.move_joints([(2.0, {"l_elbow_flex_joint": -1.0})])
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from lcmtypes import (
    arm_box_t,
    arm_waypoints_t,
    cartesian_waypoint_t,
    head_key_frame_t,
    joint_key_frame_t,
    joint_trajectory_goal_t,
    look_at_goal_t,
    move_head_goal_t,
    pose_t,
    position_priority_goal_t,
    safe_move_goal_t,
    spine_goal_t,
    tuck_goal_t,
    velocity_priority_goal_t,
)
from rosco.actions import ActionClient, ClientGoalHandle
from rosco.actions.client import DEFAULT_LOST_TIMEOUT_S
from rosco.bus import Bus
from rosco.channels import (
    JOINT_TRAJECTORY,
    LOOK_AT,
    MOVE_HEAD,
    POSITION_PRIORITY,
    SAFE_MOVE,
    SPINE,
    TUCK,
    VELOCITY_PRIORITY,
    ActionSpec,
)
from rosco.clock import Clock

IDENTITY = (0.0, 0.0, 0.0, 1.0)
Waypoint = tuple[float, Sequence[float], Sequence[float]]   # (time_from_start, xyz, quaternion xyzw)


def pose_msg(xyz: Sequence[float], quat_xyzw: Sequence[float] = IDENTITY) -> pose_t:
    pose = pose_t()
    pose.position, pose.orientation = [float(v) for v in xyz], [float(v) for v in quat_xyzw]
    return pose


class ArmClient:
    """One ActionClient per arm action, made on first use."""

    def __init__(self, bus: Bus, clock: Clock, server_timeout: float = 10.0,
                 lost_timeout: float = DEFAULT_LOST_TIMEOUT_S) -> None:
        self.bus, self.clock = bus, clock
        self.server_timeout, self.lost_timeout = server_timeout, lost_timeout
        self._clients: dict[str, ActionClient] = {}

    def client(self, spec: ActionSpec) -> ActionClient:
        if spec.name not in self._clients:
            self._clients[spec.name] = ActionClient(self.bus, self.clock, spec, lost_timeout=self.lost_timeout)
        return self._clients[spec.name]

    def close(self) -> None:
        for client in self._clients.values():
            client.close()
        self._clients.clear()

    def send(self, spec: ActionSpec, goal: Any, wait: bool = True, timeout: float | None = None,
             **kwargs: Any) -> ClientGoalHandle:
        """Sends `goal`; with `wait`, returns once it is done (cancelling it after `timeout` s wall)."""
        client = self.client(spec)
        if wait:
            return client.call(goal, timeout, server_timeout=self.server_timeout, **kwargs)
        return client.send_goal(goal, server_timeout=self.server_timeout, **kwargs)

    # -- joint space ------------------------------------------------------------
    def move_joints(self, key_frames: Iterable[tuple[float, Mapping[str, float]]], max_effort: float = 0.0,
                    **kwargs: Any) -> ClientGoalHandle:
        """arm/joint_trajectory through key frames (time_from_start s, {joint: rad})."""
        goal = joint_trajectory_goal_t()
        for time_from_start, positions in key_frames:
            frame = joint_key_frame_t()
            frame.time_from_start = float(time_from_start)
            frame.name, frame.position = list(positions), [float(v) for v in positions.values()]
            frame.n = len(frame.name)
            goal.key_frames.append(frame)
        goal.n, goal.max_effort = len(goal.key_frames), max_effort
        return self.send(JOINT_TRAJECTORY, goal, **kwargs)

    def tuck(self, left: bool, right: bool, move_duration: float = 0.0, **kwargs: Any) -> ClientGoalHandle:
        """arm/tuck: True tucks that arm, False untucks it."""
        goal = tuck_goal_t()
        goal.tuck_left, goal.tuck_right, goal.move_duration = left, right, move_duration
        return self.send(TUCK, goal, **kwargs)

    def safe_move(self, positions: Mapping[str, float], duration: float = 0.0,
                  boxes: Iterable[tuple[str, Sequence[float], Sequence[float], Sequence[float]]] = (),
                  points: np.ndarray | None = None, points_frame: str = "", point_resolution: float = 0.0,
                  **kwargs: Any) -> ClientGoalHandle:
        """arm/safe_move. boxes: (frame, centre xyz, quaternion xyzw, size xyz) each;
        points: (N, 3) in points_frame (the sensed scene)."""
        goal = safe_move_goal_t()
        goal.name, goal.position = list(positions), [float(v) for v in positions.values()]
        goal.n, goal.duration = len(goal.name), duration
        for frame, xyz, quat, size in boxes:
            box = arm_box_t()
            box.frame, box.pose, box.size = frame, pose_msg(xyz, quat), [float(v) for v in size]
            goal.boxes.append(box)
        goal.n_boxes = len(goal.boxes)
        if points is not None:
            goal.points = np.asarray(points, dtype=float).reshape(-1, 3).tolist()
            goal.n_points, goal.points_frame = len(goal.points), points_frame
        goal.point_resolution = point_resolution
        return self.send(SAFE_MOVE, goal, **kwargs)

    def spine(self, height: float, **kwargs: Any) -> ClientGoalHandle:
        goal = spine_goal_t()
        goal.height = height
        return self.send(SPINE, goal, **kwargs)

    def move_head(self, key_frames: Iterable[tuple[float, float, float]], **kwargs: Any) -> ClientGoalHandle:
        """arm/move_head through (time_from_start s, pan rad, tilt rad) key frames."""
        goal = move_head_goal_t()
        for time_from_start, pan, tilt in key_frames:
            frame = head_key_frame_t()
            frame.time_from_start, frame.pan, frame.tilt = time_from_start, pan, tilt
            goal.key_frames.append(frame)
        goal.n = len(goal.key_frames)
        return self.send(MOVE_HEAD, goal, **kwargs)

    def look_at(self, frame: str, point: Sequence[float] = (0.0, 0.0, 0.0), duration: float = 0.0,
                **kwargs: Any) -> ClientGoalHandle:
        goal = look_at_goal_t()
        goal.frame, goal.point, goal.duration = frame, [float(v) for v in point], duration
        return self.send(LOOK_AT, goal, **kwargs)

    # -- Cartesian ------------------------------------------------------------------
    def line_to(self, arm: str, xyz: Sequence[float], quat_xyzw: Sequence[float] = IDENTITY,
                frame: str = "base_footprint", linear_speed: float = 0.0, angular_speed: float = 0.0,
                max_effort: float = 0.0, timeout_s: float = 0.0, **kwargs: Any) -> ClientGoalHandle:
        """arm/position_priority: the tool frame in a straight line to (xyz, quat) in `frame`.

        In the arm's own gripper frame this is a relative move: `line_to("left", (0.15, 0, 0),
        frame="l_gripper_tool_frame")` pushes 15 cm forward from wherever the gripper is.
        """
        goal = position_priority_goal_t()
        goal.arm, goal.frame, goal.pose = arm, frame, pose_msg(xyz, quat_xyzw)
        goal.linear_speed, goal.angular_speed = linear_speed, angular_speed
        goal.max_effort, goal.timeout = max_effort, timeout_s
        return self.send(POSITION_PRIORITY, goal, **kwargs)

    def waypoints(self, frame: str, arms: Mapping[str, Iterable[Waypoint]], max_effort: float = 0.0,
                  position_tolerance: float = 0.0, angle_tolerance: float = 0.0,
                  **kwargs: Any) -> ClientGoalHandle:
        """arm/velocity_priority: {"left": [(t, xyz, quat), ...], "right": [...]} in `frame`."""
        goal = velocity_priority_goal_t()
        goal.frame = frame
        for side, points in arms.items():
            entry = arm_waypoints_t()
            entry.arm = side
            for time_from_start, xyz, quat in points:
                waypoint = cartesian_waypoint_t()
                waypoint.time_from_start, waypoint.pose = float(time_from_start), pose_msg(xyz, quat)
                entry.waypoints.append(waypoint)
            entry.n = len(entry.waypoints)
            goal.arms.append(entry)
        goal.n, goal.max_effort = len(goal.arms), max_effort
        goal.position_tolerance, goal.angle_tolerance = position_tolerance, angle_tolerance
        return self.send(VELOCITY_PRIORITY, goal, **kwargs)
