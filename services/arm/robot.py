"""The robot as every arm action sees it: joint states, run-stop, frames, kinematics, arbiter.

Each motion mode (joint, Cartesian, safe move, look-at, tuck) is a pair of functions on an
ArmRobot; the service (service.py) wires them to their action servers. The modes sit above
this module and the layers below it (kinematics, trajectory, motion), never beside each other's
wiring, so no two arm modules import each other.
"""
from __future__ import annotations

import contextlib
from typing import Iterator

import numpy as np

from lcmtypes import joint_command_t
from pr2_description import BASE_FRAME
from rosco.actions import ServerGoalHandle
from rosco.frames import Transform, TransformBuffer
from rosco.process import ProcessContext
from services.arm.collision import CollisionModel
from services.arm.kinematics import Kinematics
from services.arm.motion import Interrupted, JointArbiter, Motion
from services.robot_io import JointStates, RunStop

FRAME_WAIT_S = 3.0        # clock s a goal waits for a frame gone stale before it fails (robot_state's
                          # odom edge paused 2.4 s under load on 2 cores, 2026-12-20)


class ArmRobot:
    """The robot as the arm actions see it: joint states, run-stop, frames, kinematics, arbiter."""

    def __init__(self, ctx: ProcessContext) -> None:
        self.ctx, self.clock, self.log = ctx, ctx.clock, ctx.log
        self.joints = JointStates(ctx.bus, ctx.clock)
        self.run_stop = RunStop(ctx.bus)
        self.tf = TransformBuffer(ctx.bus, ctx.clock)
        self.kin = Kinematics()
        self.collision = CollisionModel(self.kin)
        self.arbiter = JointArbiter()
        self._seq = 0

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
