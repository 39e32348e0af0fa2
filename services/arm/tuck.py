"""arm/tuck: tuck or untuck each arm with the PR2 tuck action's presets and safe ordering.

The order is that of pr2_tuck_arms_action (docs/pr2.md §Tuck presets): whenever the left arm has
to move, the right arm first lifts out of the way (r_arm_up_traj); the left arm passes
through l_arm_untucked to clear the body; the right arm tucks and untucks through
r_arm_approach. Each waypoint takes `move_duration` (2.5 s by default), longer where the
joint velocity limits need it. The plan is made up front from the arms' classification and
what each step leaves them as, so feedback can count steps.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from lcmtypes import arm_motion_feedback_t, tuck_goal_t, tuck_result_t
from pr2_description import ARM_JOINTS, TUCK_PRESETS
from services.arm.motion import GoalFailed
from services.arm.playback import follow
from services.arm.robot import ArmRobot
from services.arm.trajectory import key_frame_path, segment_time, wrap
from services.robot_io import arm_state

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle

MOVE_DURATION_S = 2.5        # the PR2 action's default time per waypoint
SPEED_FRACTION = 0.8         # of the velocity limits, when a waypoint needs more than move_duration


@dataclass(frozen=True)
class Step:
    side: str                # "left" or "right"
    presets: tuple[str, ...]  # TUCK_PRESETS names, in order


def plan(left: str, right: str, tuck_left: bool, tuck_right: bool) -> list[Step]:
    """The moves that bring arms classified `left`/`right` to the goal, in the PR2 order."""
    state = {"left": left, "right": right}
    steps: list[Step] = []

    def go(side: str, *presets: str) -> None:
        steps.append(Step(side, presets))
        state[side] = arm_state(TUCK_PRESETS[presets[-1]], side)

    def tuck_l() -> None:
        if state["left"] != "tucked":
            go("right", "r_arm_up_traj")
            if state["left"] != "untucked":
                go("left", "l_arm_untucked")
            go("left", "l_arm_tucked")
            go("right", "r_arm_untucked")

    def untuck_l() -> None:
        if state["left"] != "untucked":
            go("right", "r_arm_up_traj")
            go("left", "l_arm_untucked")

    def tuck_r() -> None:
        if state["right"] != "tucked":
            go("right", "r_arm_approach", "r_arm_tucked")

    def untuck_r() -> None:
        if state["right"] == "tucked":
            go("right", "r_arm_approach", "r_arm_untucked")
        elif state["right"] != "untucked":
            go("right", "r_arm_untucked")

    order = {(True, True): (tuck_l, tuck_r), (True, False): (untuck_r, tuck_l),
             (False, True): (untuck_l, tuck_r), (False, False): (untuck_l, untuck_r)}
    for move in order[(bool(tuck_left), bool(tuck_right))]:
        move()
    return steps


def validate(robot: ArmRobot, goal: tuck_goal_t) -> str | None:
    if goal.move_duration < 0:
        return f"move_duration must be >= 0 s (0: {MOVE_DURATION_S:g} s), got {goal.move_duration:g}"
    return None


def _result(robot: ArmRobot) -> tuck_result_t:
    positions = dict(robot.joints.position)
    result = tuck_result_t()
    result.left_state, result.right_state = arm_state(positions, "left"), arm_state(positions, "right")
    result.left_tucked, result.right_tucked = result.left_state == "tucked", result.right_state == "tucked"
    return result


def execute(robot: ArmRobot, handle: "ServerGoalHandle") -> tuck_result_t:
    goal: tuck_goal_t = handle.goal
    move_duration = goal.move_duration or MOVE_DURATION_S
    before = _result(robot)
    steps = plan(before.left_state, before.right_state, goal.tuck_left, goal.tuck_right)
    limits = robot.kin.limits
    with robot.motion(handle, ARM_JOINTS["left"] + ARM_JOINTS["right"], "arm/tuck") as motion:
        for index, step in enumerate(steps):
            names = ARM_JOINTS[step.side]
            start = robot.positions(names)
            max_velocity = np.array([limits[n].velocity for n in names])
            times, rows, previous, t = [], [], start, 0.0
            for preset in step.presets:
                target = np.array([TUCK_PRESETS[preset][n] for n in names])
                # Continuous joints (forearm and wrist roll) take the short way round.
                target = np.array([p + wrap(q - p) if limits[n].continuous else q
                                   for n, p, q in zip(names, previous, target)])
                t += segment_time(target - previous, max_velocity, SPEED_FRACTION, move_duration)
                times.append(t)
                rows.append(target)
                previous = target
            path = key_frame_path(names, start, times, np.array(rows), limits)
            stage = f"{step.side} arm to {' then '.join(step.presets)}"

            def feedback(elapsed: float, _tracking: np.ndarray, index: int = index, stage: str = stage,
                         duration: float = path.duration) -> None:
                msg = arm_motion_feedback_t()
                msg.stage, msg.elapsed = stage, motion.elapsed()
                msg.progress = (index + min(1.0, elapsed / duration)) / len(steps)
                handle.publish_feedback(msg)

            try:
                follow(motion, path, on_feedback=feedback)
            except GoalFailed as failure:
                raise GoalFailed(f"{failure} while moving the {stage}", _result(robot)) from None
    result = _result(robot)
    wanted = {side: "tucked" if tucked else "untucked"
              for side, tucked in (("left", goal.tuck_left), ("right", goal.tuck_right))}
    got = {"left": result.left_state, "right": result.right_state}
    wrong = [f"the {side} arm ended '{got[side]}' instead of '{wanted[side]}'" for side in wanted
             if got[side] != wanted[side]]
    if wrong:
        raise GoalFailed("; ".join(wrong), result)
    return result
