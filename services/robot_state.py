"""The robot_state process: the robot's links and its odometry as frames on `tf`.

Like ROS's robot_state_publisher: joint states in, one transform per URDF joint out
(parent link -> child link, by Pinocchio forward kinematics on the same URDF the simulator
uses), and odom -> base_footprint from wheel odometry. Fixed joints are sent as static
edges once a second, moving ones at PUBLISH_HZ of sim time.
"""
from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

import pr2_description
from lcmtypes import joint_state_t, odometry_t, transform_t
from rosco.frames import Transform, publish_transforms, transform_msg
from rosco.process import ProcessContext

PUBLISH_HZ = 50.0
STATIC_PERIOD_S = 1.0


class RobotModel:
    """Forward kinematics of the URDF: joint positions by name -> every link's pose."""

    def __init__(self) -> None:
        self.model = pr2_description.model()
        self.data = self.model.createData()
        self.q = pin.neutral(self.model)
        self.edges = pr2_description.joint_tree()
        self._frame_id = {f.name: i for i, f in enumerate(self.model.frames)}
        self._slots = {self.model.names[j]: (self.model.joints[j].idx_q, self.model.joints[j].nq)
                       for j in range(1, self.model.njoints)}

    def set_positions(self, names: list[str], positions: list[float]) -> None:
        for name, value in zip(names, positions):
            slot = self._slots.get(name)
            if slot is None:
                continue
            start, nq = slot
            if nq == 2:  # continuous joint: (cos, sin)
                self.q[start:start + 2] = np.cos(value), np.sin(value)
            else:
                self.q[start] = value

    def edge_transforms(self) -> list[tuple[str, str, bool, Transform]]:
        pin.framesForwardKinematics(self.model, self.data, self.q)
        out = []
        for parent, child, fixed in self.edges:
            placement = self.data.oMf[self._frame_id[parent]].actInv(self.data.oMf[self._frame_id[child]])
            out.append((parent, child, fixed, Transform.from_matrix(placement.homogeneous)))
        return out


def main() -> None:
    ctx = ProcessContext("robot_state")
    robot = RobotModel()
    lock = threading.Lock()
    heard: dict[str, float] = {"joints": -1.0, "static": -1e9}

    def on_joints(msg: joint_state_t) -> None:
        with lock:
            robot.set_positions(list(msg.name), list(msg.position))
            heard["joints"] = msg.header.utime / 1e6

    def on_odom(msg: odometry_t) -> None:
        odom = Transform.from_xyz_quat(msg.pose.position, msg.pose.orientation)
        publish_transforms(ctx.bus, [transform_msg("odom", "base_footprint", msg.header.utime, odom)])

    ctx.bus.subscribe("joint_states", joint_state_t, on_joints)
    ctx.bus.subscribe("base/odom", odometry_t, on_odom)
    ctx.bus.start()
    rate = ctx.clock.rate(PUBLISH_HZ)
    ctx.log.info("publishing the PR2's link frames on tf")
    while rate.sleep(ctx.stop):
        with lock:
            if heard["joints"] < 0:
                continue
            edges = robot.edge_transforms()
        utime = ctx.clock.now_utime()
        send_static = ctx.clock.now() - heard["static"] >= STATIC_PERIOD_S
        if send_static:
            heard["static"] = ctx.clock.now()
        messages: list[transform_t] = [transform_msg(parent, child, utime, t, is_static=fixed)
                                       for parent, child, fixed, t in edges if send_static or not fixed]
        publish_transforms(ctx.bus, messages)
    ctx.close()


if __name__ == "__main__":
    main()
