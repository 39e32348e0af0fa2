"""arm/safe_move: to joint angles without hitting the robot itself or the scene as sensed.

The scene is what the goal carries: boxes and/or points (e.g. a point cloud from
perception, in any frame), frozen in base_footprint at the goal's start. The service does
not subscribe to sensors itself, so a behavior passes in what it has seen. Planning is in
the joint space of the goal's joints with every other joint where it is: the straight line
if it is free (checked every CHECK_STEP_RAD), else RRT-connect, shortcut; the path is then
played with a stop at each waypoint, so the arm moves along exactly the checked segments.
It fails if the arm starts in contact (or within OBSTACLE_MARGIN of the scene) or the goal
collides.
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Callable

import numpy as np

from lcmtypes import arm_motion_feedback_t, safe_move_goal_t, safe_move_result_t
from pr2_description import ARM_JOINTS
from services.arm.collision import OBSTACLE_MARGIN, Scene
from services.arm.motion import GoalFailed
from services.arm.playback import follow
from services.arm.poses import pose_transform
from services.arm.robot import ArmRobot
from services.arm.trajectory import check_joints, key_frame_path, segment_time, wrap

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle

ARM_JOINT_NAMES = [*ARM_JOINTS["left"], *ARM_JOINTS["right"]]
POINT_RESOLUTION_M = 0.02
MAX_POINTS = 200_000
SPEED_FRACTION = 0.5          # of the velocity limits
MIN_SEGMENT_S = 0.5
RRT_STEP_RAD = 0.2
RRT_MAX_ITERATIONS = 4000
PLANNING_BUDGET_S = 5.0       # wall
SHORTCUT_TRIES = 60


def validate(robot: ArmRobot, goal: safe_move_goal_t) -> str | None:
    if goal.n == 0:
        return "the goal names no joints"
    if len(set(goal.name)) != len(goal.name):
        return "the goal names a joint twice"
    check_joints(dict(zip(goal.name, goal.position)), robot.kin.limits, ARM_JOINT_NAMES, "goal")
    if not math.isfinite(goal.duration) or goal.duration < 0:
        return f"duration must be >= 0 s (0: from the velocity limits), got {goal.duration:g}"
    if goal.point_resolution < 0:
        return f"point_resolution must be >= 0 m (0: {POINT_RESOLUTION_M:g}), got {goal.point_resolution:g}"
    if goal.n_points > MAX_POINTS:
        return f"{goal.n_points} points is too many; send at most {MAX_POINTS} (downsample the cloud)"
    for index, box in enumerate(goal.boxes):
        if min(box.size) <= 0:
            return f"box {index + 1}: every size must be > 0 m, got {tuple(box.size)}"
        robot.base_from(box.frame)
    if goal.n_points:
        robot.base_from(goal.points_frame)
    return None


def _scene(robot: ArmRobot, goal: safe_move_goal_t, names: list[str]) -> Scene:
    boxes = [(f"box {i}", robot.base_from(box.frame) * pose_transform(box.pose, f"box {i}"),
              np.array(box.size, dtype=float)) for i, box in enumerate(goal.boxes, start=1)]
    points = None
    if goal.n_points:
        points = robot.base_from(goal.points_frame).apply(np.array(goal.points, dtype=float))
    return robot.collision.scene(dict(robot.joints.position), names, boxes, points,
                                   goal.point_resolution or POINT_RESOLUTION_M)


def rrt_connect(scene: Scene, start: np.ndarray, goal: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                rng: np.random.Generator, deadline: float,
                check: Callable[[], None] = lambda: None) -> list[np.ndarray] | None:
    """A collision-free joint-space path from start to goal (both free), or None.

    `check` runs every iteration (it raises to stop planning: a cancel, the run-stop)."""
    trees = ([start], [-1]), ([goal], [-1])

    def nearest(tree, q: np.ndarray) -> int:
        return int(np.argmin(np.linalg.norm(np.array(tree[0]) - q, axis=1)))

    def extend(tree, q: np.ndarray) -> tuple[int, bool]:
        """Steps from the nearest node towards q; (new node or -1, reached q)."""
        i = nearest(tree, q)
        delta = q - tree[0][i]
        distance = float(np.linalg.norm(delta))
        reached = distance <= RRT_STEP_RAD
        new = q if reached else tree[0][i] + delta * (RRT_STEP_RAD / distance)
        if not scene.segment_free(tree[0][i], new):
            return -1, False
        tree[0].append(new)
        tree[1].append(i)
        return len(tree[0]) - 1, reached

    def branch(tree, i: int) -> list[np.ndarray]:
        out = []
        while i >= 0:
            out.append(tree[0][i])
            i = tree[1][i]
        return out

    a, b = trees
    for _ in range(RRT_MAX_ITERATIONS):
        if time.monotonic() > deadline:
            return None
        check()
        new, _ = extend(a, rng.uniform(lower, upper))
        if new >= 0:
            while True:  # connect: grow the other tree towards the new node until blocked
                other, reached = extend(b, a[0][new])
                if other < 0:
                    break
                if reached:
                    path_a, path_b = branch(a, new)[::-1], branch(b, other)
                    path = path_a + path_b[1:]
                    return path if np.allclose(path[0], start) else path[::-1]
        a, b = b, a
    return None


def shortcut(scene: Scene, path: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
    """Drops waypoints wherever a straight segment between two of them is free."""
    path = list(path)
    for _ in range(SHORTCUT_TRIES):
        if len(path) <= 2:
            break
        i, j = sorted(rng.choice(len(path), 2, replace=False))
        if j > i + 1 and scene.segment_free(path[i], path[j]):
            path = path[:i + 1] + path[j:]
    return path


def plan(scene: Scene, start: np.ndarray, goal: np.ndarray, lower: np.ndarray, upper: np.ndarray,
         check: Callable[[], None] = lambda: None, seed: int = 0) -> tuple[list[np.ndarray], str]:
    """The straight line if it is free, else RRT-connect shortcut; (waypoints, planner)."""
    if scene.segment_free(start, goal):
        return [start, goal], "direct"
    rng = np.random.default_rng(seed)
    path = rrt_connect(scene, start, goal, lower, upper, rng, time.monotonic() + PLANNING_BUDGET_S, check)
    if path is None:
        raise GoalFailed(f"no collision-free path found within {PLANNING_BUDGET_S:g} s of planning")
    return shortcut(scene, path, rng), "rrt_connect"


def execute(robot: ArmRobot, handle: "ServerGoalHandle") -> safe_move_result_t:
    goal: safe_move_goal_t = handle.goal
    names = list(goal.name)
    limits = robot.kin.limits
    started = time.monotonic()

    def feedback(stage: str, progress: float) -> None:
        msg = arm_motion_feedback_t()
        msg.stage, msg.progress, msg.elapsed = stage, progress, motion.elapsed()
        handle.publish_feedback(msg)

    with robot.motion(handle, names, "arm/safe_move") as motion:
        feedback("planning", 0.0)
        scene = _scene(robot, goal, names)
        start = robot.positions(names)
        target = np.array([s + wrap(g - s) if limits[n].continuous else g
                           for n, s, g in zip(names, start, goal.position)])
        in_contact = scene.contacts(start)
        if in_contact:
            raise GoalFailed(f"starts in contact (or within {OBSTACLE_MARGIN * 100:.0f} cm of the scene): "
                             f"{'; '.join(in_contact)}")
        at_goal = scene.contacts(target)
        if at_goal:
            raise GoalFailed(f"the goal collides: {'; '.join(at_goal)}")
        # Continuous joints sample one turn around where they are.
        lower = np.array([s - math.pi if limits[n].continuous else limits[n].lower for n, s in zip(names, start)])
        upper = np.array([s + math.pi if limits[n].continuous else limits[n].upper for n, s in zip(names, start)])
        waypoints, planner = plan(scene, start, target, lower, upper, motion.check)
        planning_time = time.monotonic() - started
        max_velocity = np.array([limits[n].velocity for n in names])
        durations = [segment_time(b - a, max_velocity, SPEED_FRACTION, MIN_SEGMENT_S)
                     for a, b in zip(waypoints, waypoints[1:])]
        if goal.duration:
            durations = [max(d, goal.duration * d / sum(durations)) for d in durations]
        path = key_frame_path(names, start, np.cumsum(durations), np.array(waypoints[1:]), limits,
                              stop_at_key_frames=True)
        stage = f"moving ({planner}, {len(waypoints)} waypoints)"

        def moving(t: float, _tracking: np.ndarray) -> None:
            feedback(stage, min(1.0, t / path.duration))

        error, reached = follow(motion, path, on_feedback=moving)
    result = safe_move_result_t()
    result.planner, result.n_waypoints, result.planning_time = planner, len(waypoints), planning_time
    result.name, result.error, result.n = names, error.tolist(), len(names)
    if not reached:
        worst = int(np.argmax(np.abs(error)))
        raise GoalFailed(f"did not reach the goal: {names[worst]} is {error[worst]:+.3f} rad off", result)
    return result
