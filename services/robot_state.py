"""The robot_state process: the robot's links and its odometry as frames on `tf`.

Like ROS's robot_state_publisher: joint states in, one transform per URDF joint out
(parent link -> child link, by Pinocchio forward kinematics on the same URDF the simulator
uses), and odom -> base_footprint from wheel odometry. Fixed joints are sent as static
edges once a second. A moving edge is sent when it moved, at most at PUBLISH_HZ of sim time,
and every KEEPALIVE_S while it holds still, so listeners never find it stale: a robot at rest
costs its listeners a few messages a second, not fifty. All edges of a tick are computed in
one pass (one forward kinematics, one batched matrix-to-quaternion conversion).
"""
from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

import pr2_description
from lcmtypes import joint_state_t, odometry_t, transform_t
from rosco.frames import ChangedEdges, publish_transforms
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
        frame_id = {f.name: i for i, f in enumerate(self.model.frames)}
        self._parents = [frame_id[parent] for parent, _, _ in self.edges]
        self._children = [frame_id[child] for _, child, _ in self.edges]
        self._slots = {self.model.names[j]: (self.model.joints[j].idx_q, self.model.joints[j].nq)
                       for j in range(1, self.model.njoints)}
        self._layouts: dict[tuple[str, ...], tuple[np.ndarray, ...]] = {}

    def set_positions(self, names: list[str], positions: list[float]) -> None:
        """Joint positions by name; names the model does not have are ignored (the grippers' gap)."""
        plain, plain_at, turning, turning_at = self._layout(tuple(names))
        values = np.asarray(positions, dtype=float)
        self.q[plain] = values[plain_at]
        angles = values[turning_at]          # continuous joints: (cos, sin)
        self.q[turning], self.q[turning + 1] = np.cos(angles), np.sin(angles)

    def _layout(self, names: tuple[str, ...]) -> tuple[np.ndarray, ...]:
        """Where each named value goes in q, worked out once per list of names."""
        layout = self._layouts.get(names)
        if layout is None:
            plain, plain_at, turning, turning_at = [], [], [], []
            for index, name in enumerate(names):
                slot = self._slots.get(name)
                if slot is not None:
                    (turning if slot[1] == 2 else plain).append(slot[0])
                    (turning_at if slot[1] == 2 else plain_at).append(index)
            layout = self._layouts[names] = tuple(np.array(v, dtype=int) for v in (plain, plain_at, turning, turning_at))
        return layout

    def edge_poses(self, which: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """parent <- child of the edges `which` (indices into self.edges): translations (N, 3)
        and quaternions (N, 4, x y z w)."""
        pin.framesForwardKinematics(self.model, self.data, self.q)
        placements = self.data.oMf
        parents = np.stack([placements[self._parents[i]].homogeneous for i in which])
        children = np.stack([placements[self._children[i]].homogeneous for i in which])
        relative = np.linalg.inv(parents) @ children
        return relative[:, :3, 3].copy(), Rotation.from_matrix(relative[:, :3, :3]).as_quat()


def edge_msg(parent: str, child: str, utime: int, xyz: np.ndarray, quat: np.ndarray,
             is_static: bool = False) -> transform_t:
    msg = transform_t()
    msg.header.utime, msg.header.frame_id, msg.child_frame_id = utime, parent, child
    msg.translation, msg.rotation, msg.is_static = xyz.tolist(), quat.tolist(), is_static
    return msg


def main() -> None:
    ctx = ProcessContext("robot_state")
    robot = RobotModel()
    fixed = np.flatnonzero([is_fixed for _, _, is_fixed in robot.edges])
    moving = np.flatnonzero([not is_fixed for _, _, is_fixed in robot.edges])
    fixed_xyz, fixed_quat = robot.edge_poses(fixed)      # the same at any joint positions
    links = ChangedEdges(len(moving))
    odom_edge = ChangedEdges(1)
    lock = threading.Lock()
    heard: dict[str, float] = {"static": -1e9}
    newest: list[joint_state_t] = []            # the newest joint states, read once per tick
    computed_at: np.ndarray | None = None       # the joint positions of xyz and quat

    def on_joints(msg: joint_state_t) -> None:
        with lock:                              # 100 Hz in, tf at PUBLISH_HZ: keep only the newest
            newest[:] = [msg]

    def on_odom(msg: odometry_t) -> None:
        stamp = msg.header.utime / 1e6
        xyz, quat = np.array([msg.pose.position]), np.array([msg.pose.orientation])
        edges = [edge_msg("odom", "base_footprint", int(round(t * 1e6)), p, r)
                 for _, t, p, r in odom_edge.select(stamp, xyz, quat)]
        if edges:
            publish_transforms(ctx.bus, edges)

    ctx.bus.subscribe("joint_states", joint_state_t, on_joints)
    ctx.bus.subscribe("base/odom", odometry_t, on_odom)
    ctx.bus.start()
    rate = ctx.clock.rate(PUBLISH_HZ)
    ctx.log.info("publishing the PR2's link frames on tf")
    while rate.sleep(ctx.stop):
        with lock:
            if not newest:
                continue
            robot.set_positions(list(newest[0].name), list(newest[0].position))
            if computed_at is None or not np.array_equal(robot.q, computed_at):
                xyz, quat = robot.edge_poses(moving)
                computed_at = robot.q.copy()
        now = ctx.clock.now()
        messages: list[transform_t] = []
        if now - heard["static"] >= STATIC_PERIOD_S:
            heard["static"] = now
            utime = ctx.clock.now_utime()
            messages += [edge_msg(robot.edges[i][0], robot.edges[i][1], utime, fixed_xyz[k], fixed_quat[k],
                                  is_static=True) for k, i in enumerate(fixed)]
        for k, stamp, p, r in links.select(now, xyz, quat):
            parent, child, _ = robot.edges[moving[k]]
            messages.append(edge_msg(parent, child, int(round(stamp * 1e6)), p, r))
        if messages:
            publish_transforms(ctx.bus, messages)
    ctx.close()


if __name__ == "__main__":
    main()
