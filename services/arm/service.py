"""The arm service process: every arm, torso and head action, sharing one view of the robot.

Each action runs its goals in parallel (policy "parallel"); the joint arbiter makes sure
only one goal at a time moves any joint, so e.g. the head can look while an arm moves, but
a new tuck takes the arms over from a running trajectory. Goals are refused while the
run-stop is engaged, and the errors of every goal are in words a user can act on.
"""
from __future__ import annotations

from typing import Any, Callable

from rosco.actions import ActionServer, ServerGoalHandle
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
from rosco.frames import FrameError, StaleFrameError
from rosco.process import ProcessContext
from services.arm import cartesian, joint_motion, look_at, safe_move, tuck
from services.arm.motion import RUN_STOP_TEXT, GoalFailed, Interrupted
from services.arm.robot import ArmRobot
from services.arm.trajectory import GoalError

Validate = Callable[[ArmRobot, Any], str | None]
Execute = Callable[[ArmRobot, ServerGoalHandle], Any]

ACTIONS: tuple[tuple[ActionSpec, Validate, Execute], ...] = (
    (JOINT_TRAJECTORY, joint_motion.validate_joint_trajectory, joint_motion.execute_joint_trajectory),
    (TUCK, tuck.validate, tuck.execute),
    (VELOCITY_PRIORITY, cartesian.validate_velocity_priority, cartesian.execute_velocity_priority),
    (POSITION_PRIORITY, cartesian.validate_position_priority, cartesian.execute_position_priority),
    (SAFE_MOVE, safe_move.validate, safe_move.execute),
    (SPINE, joint_motion.validate_spine, joint_motion.execute_spine),
    (MOVE_HEAD, joint_motion.validate_move_head, joint_motion.execute_move_head),
    (LOOK_AT, look_at.validate, look_at.execute),
)


class ArmService:
    """The arm actions' servers, each validating and running its goals on one ArmRobot."""

    def __init__(self, ctx: ProcessContext) -> None:
        self.ctx, self.clock = ctx, ctx.clock
        self.robot = ArmRobot(ctx)
        self.servers: list[ActionServer] = []

    def start(self) -> "ArmService":
        self.servers = [ActionServer(self.ctx.bus, self.clock, spec, self._runner(execute),
                                     validate=self._validator(validate), policy="parallel").start()
                        for spec, validate, execute in ACTIONS]
        return self

    def close(self) -> None:
        for server in self.servers:
            server.close()

    # -- actions --------------------------------------------------------------
    def _validator(self, validate: Validate) -> Callable[[Any], str | None]:
        def checked(goal: Any) -> str | None:
            if self.robot.run_stop.engaged:
                return f"{RUN_STOP_TEXT}: no new goals until it is released"
            if self.robot.joints.stamp < 0:
                return "no joint states from the robot yet (is sim_bridge running?)"
            try:
                return validate(self.robot, goal)
            except StaleFrameError:
                return None   # maybe only a lagging publisher: execute waits for it (base_from)
            except (GoalError, FrameError) as err:
                return str(err)
        return checked

    def _runner(self, execute: Execute) -> Callable[[ServerGoalHandle], Any]:
        def run(handle: ServerGoalHandle) -> Any:
            try:
                return execute(self.robot, handle)
            except Interrupted as stop:
                if stop.kind in ("cancel", "takeover"):
                    handle.preempted(text=str(stop))
                else:
                    handle.abort(text=str(stop))
            except GoalFailed as failure:
                handle.abort(failure.result, text=str(failure))
            except (GoalError, FrameError) as err:
                handle.abort(text=str(err))
            return None
        return run


def main() -> None:
    ctx = ProcessContext("arm")
    service = ArmService(ctx).start()
    ctx.log.info("serving %s on %s", ", ".join(spec.name for spec, _, _ in ACTIONS), ctx.bus.url)
    ctx.spin()
    service.close()
    ctx.close()
