"""The arm service process: every arm, torso and head action, sharing one view of the robot.

Each action runs its goals in parallel (policy "parallel"); the joint arbiter makes sure
only one goal at a time moves any joint, so e.g. the head can look while an arm moves, but
a new tuck takes the arms over from a running trajectory. Goals are refused while the
run-stop is engaged, and the errors of every goal are in words a user can act on.
"""
from __future__ import annotations

import contextlib
from typing import Any, Callable, Iterator

import numpy as np

from lcmtypes import joint_command_t
from pr2_description import BASE_FRAME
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
from rosco.frames import FrameError, StaleFrameError, Transform, TransformBuffer
from rosco.process import ProcessContext
from services.arm import cartesian, joint_motion, look_at, safe_move, tuck
from services.arm.collision import CollisionModel
from services.arm.kinematics import Kinematics
from services.arm.motion import RUN_STOP_TEXT, GoalFailed, Interrupted, JointArbiter, Motion
from services.arm.trajectory import GoalError
from services.robot_io import JointStates, RunStop

FRAME_WAIT_S = 1.0        # clock s a goal waits for a frame gone stale before it fails

Validate = Callable[["ArmService", Any], str | None]
Execute = Callable[["ArmService", ServerGoalHandle], Any]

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
    """The robot as the arm actions see it: joint states, run-stop, frames, kinematics, arbiter."""

    def __init__(self, ctx: ProcessContext) -> None:
        self.ctx, self.clock, self.log = ctx, ctx.clock, ctx.log
        self.joints = JointStates(ctx.bus, ctx.clock)
        self.run_stop = RunStop(ctx.bus)
        self.tf = TransformBuffer(ctx.bus, ctx.clock)
        self.kin = Kinematics()
        self.collision = CollisionModel(self.kin)
        self.arbiter = JointArbiter()
        self.servers: list[ActionServer] = []
        self._seq = 0

    def start(self) -> "ArmService":
        self.servers = [ActionServer(self.ctx.bus, self.clock, spec, self._runner(execute),
                                     validate=self._validator(validate), policy="parallel").start()
                        for spec, validate, execute in ACTIONS]
        return self

    def close(self) -> None:
        for server in self.servers:
            server.close()

    # -- the robot ------------------------------------------------------------
    def positions(self, names: list[str]) -> np.ndarray:
        position = self.joints.position
        return np.array([position[n] for n in names])

    def publish_command(self, names: list[str], positions: np.ndarray, velocities: np.ndarray,
                        max_effort: float) -> None:
        msg = joint_command_t()
        self._seq += 1
        msg.header.utime, msg.header.seq = self.clock.now_utime(), self._seq
        msg.name, msg.n = list(names), len(names)
        msg.position = [float(v) for v in positions]
        msg.velocity = [float(v) for v in velocities]
        limits = self.kin.limits
        msg.max_effort = [limits[n].effort if max_effort <= 0 else min(max_effort, limits[n].effort)
                          for n in names]
        self.ctx.bus.publish("joint_command", msg)

    def base_from(self, frame: str) -> Transform:
        """base_footprint <- frame now (empty: base_footprint). The robot's own links come from
        forward kinematics of the joint states (what the controllers use, never stale); every
        other frame (odom, map, named frames) from tf, waiting up to FRAME_WAIT_S for an edge
        gone stale (its publisher may only lag on a loaded machine) except in validation."""
        if not frame or frame == BASE_FRAME:
            return Transform.identity()
        if self.kin.has_frame(frame):
            q = self.kin.configuration(dict(self.joints.position))
            return Transform.from_matrix(self.kin.frame_pose(self.kin.new_data(), q, frame).homogeneous)
        return self.tf.lookup(BASE_FRAME, frame, wait_s=FRAME_WAIT_S)

    @contextlib.contextmanager
    def motion(self, handle: ServerGoalHandle, joints: list[str], label: str) -> Iterator[Motion]:
        """Claims `joints` for the goal; on a cancel or a failure the joints hold where they are."""
        motion = Motion(self, handle, joints, label)
        try:
            yield motion
        except Interrupted as stop:
            if stop.kind in ("cancel", "stale"):
                motion.hold()
            raise
        except Exception:
            motion.hold()
            raise
        finally:
            motion.close()

    # -- actions --------------------------------------------------------------
    def _validator(self, validate: Validate) -> Callable[[Any], str | None]:
        def checked(goal: Any) -> str | None:
            if self.run_stop.engaged:
                return f"{RUN_STOP_TEXT}: no new goals until it is released"
            if self.joints.stamp < 0:
                return "no joint states from the robot yet (is sim_bridge running?)"
            try:
                return validate(self, goal)
            except StaleFrameError:
                return None   # maybe only a lagging publisher: execute waits for it (base_from)
            except (GoalError, FrameError) as err:
                return str(err)
        return checked

    def _runner(self, execute: Execute) -> Callable[[ServerGoalHandle], Any]:
        def run(handle: ServerGoalHandle) -> Any:
            try:
                return execute(self, handle)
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
