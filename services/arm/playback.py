"""Playing a joint path on a motion: the loop every joint-space mode shares.

`follow` commands the path's setpoints at COMMAND_HZ, tells a blocked joint (far behind and
not moving) from a late one, and settles at the end; the modes (joint trajectories, the head,
tuck, safe move, look-at) only build their paths and results.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from lcmtypes import arm_motion_feedback_t, head_result_t
from pr2_description import HEAD_JOINTS, TORSO_JOINT
from services.arm.motion import COMMAND_HZ, GoalFailed, Motion
from services.arm.robot import ArmRobot
from services.arm.trajectory import Path

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle

GOAL_TOLERANCE = {"rad": 0.005, "m": 0.001}    # final |error| for "reached"
STUCK_ERROR = {"rad": 0.25, "m": 0.02}         # tracking error that, held STUCK_S, means stuck...
STUCK_PROGRESS = {"rad": 0.05, "m": 0.005}     # ...if the joint moved less than this meanwhile
STUCK_S = 0.5
STALL_S = 0.1                                  # sim: a gap this long in commands or joint states
MAX_STEP_S = 0.05                              # sim: most path time one control period may advance
SETTLE_S = 1.0


def _per_joint(names: list[str], table: dict[str, float]) -> np.ndarray:
    return np.array([table["m" if name == TORSO_JOINT else "rad"] for name in names])


def follow(motion: Motion, path: Path, *, max_effort: float = 0.0, settle_s: float = SETTLE_S,
           on_feedback: Callable[[float, np.ndarray], None] | None = None) -> tuple[np.ndarray, bool]:
    """Plays `path`; returns (final target - measured, reached within tolerance)."""
    robot, names = motion.robot, path.names
    tolerance, stuck_error = _per_joint(names, GOAL_TOLERANCE), _per_joint(names, STUCK_ERROR)
    stuck_progress = _per_joint(names, STUCK_PROGRESS)
    final = path.position(path.duration)
    t = 0.0                                  # path time
    last = robot.clock.now()
    stuck_since: float | None = None
    stuck_from = np.zeros(len(names))
    settling_since: float | None = None
    rate = robot.clock.rate(COMMAND_HZ)
    while True:
        motion.check()
        now = robot.clock.now()
        # The path never jumps ahead: after a stalled period (a loaded machine) it resumes
        # where it was and takes longer, instead of lunging at full speed to catch up.
        t, last, gap = t + min(now - last, MAX_STEP_S), now, now - last
        setpoint = path.position(t)
        motion.command(names, setpoint, path.velocity(t), max_effort)
        measured = robot.positions(names)
        tracking = np.abs(setpoint - measured)
        over = tracking > stuck_error
        # A stall of the loop or of the joint states restarts the window: the arm cannot
        # follow setpoints it was not sent, nor be seen doing so.
        stalled = gap > STALL_S or now - robot.joints.stamp > STALL_S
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


def stage_feedback(handle: "ServerGoalHandle", motion: Motion, path: Path,
                   stage: str) -> Callable[[float, np.ndarray], None]:
    """A `follow` feedback callback that reports `stage` and the progress along `path`."""
    def feedback(t: float, _tracking: np.ndarray) -> None:
        msg = arm_motion_feedback_t()
        msg.stage, msg.elapsed = stage, motion.elapsed()
        msg.progress = 1.0 if path.duration == 0 else min(1.0, t / path.duration)
        handle.publish_feedback(msg)
    return feedback


def head_result(robot: ArmRobot, error: np.ndarray, reached: bool,
                pointing_error: float = 0.0) -> head_result_t:
    """The head's result; raises GoalFailed (with it) when the head did not get there."""
    result = head_result_t()
    result.pan, result.tilt = (float(v) for v in robot.positions(HEAD_JOINTS))
    result.pan_error, result.tilt_error = float(error[0]), float(error[1])
    result.pointing_error = pointing_error
    if not reached:
        raise GoalFailed(f"the head stopped {result.pan_error:+.3f} rad (pan), {result.tilt_error:+.3f} rad "
                         f"(tilt) from its goal", result)
    return result
