"""The PR2 in PyBullet: loads pr2_description's URDF into a physics client.

The description (names, limits, presets) is pr2_description's; this module only adds what the
simulator needs to hold the robot: name -> index maps and motors switched off.
"""
from __future__ import annotations

from dataclasses import dataclass

import pybullet as p

from pr2_description import BASE_FRAME, PR2_URDF


@dataclass
class PR2Body:
    """A PR2 loaded into one PyBullet client, with name → index maps for its joints and links."""

    client: int
    body_id: int
    joint_index: dict[str, int]
    link_index: dict[str, int]
    movable_joints: list[str]

    def reset_joints(self, positions: dict[str, float]) -> None:
        """Teleport joints (zero velocity); for set-up only, not for motion during a run."""
        for name, position in positions.items():
            p.resetJointState(self.body_id, self.joint_index[name], position, 0.0, physicsClientId=self.client)


def load_pr2(
    client: int,
    base_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
    base_yaw: float = 0.0,
    fixed_base: bool = False,
) -> PR2Body:
    """Load pr2.urdf with base_footprint at `base_xyz` (z = floor), heading `base_yaw`.

    The base does not touch the floor (no wheels; the base box is 0.051 m up): the simulator
    holds and moves it as a whole, e.g. with a fixed constraint it updates each step, or pass
    `fixed_base=True` and teleport it. Self-collision is off.

    PyBullet gives every movable joint a velocity motor that brakes it; these are switched off
    for all movable joints (arms, torso, head, fingers), so the simulator owns every joint and must
    command each one every step (position control for torso, head and fingers; bounded torque or
    bounded-force position control for the arms). URDF joint damping is applied by PyBullet.
    """

    body_id = p.loadURDF(
        str(PR2_URDF),
        basePosition=base_xyz,
        baseOrientation=p.getQuaternionFromEuler((0.0, 0.0, base_yaw)),
        useFixedBase=fixed_base,
        flags=p.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=client,
    )
    joint_index: dict[str, int] = {}
    link_index: dict[str, int] = {BASE_FRAME: -1}
    movable: list[str] = []
    for index in range(p.getNumJoints(body_id, physicsClientId=client)):
        info = p.getJointInfo(body_id, index, physicsClientId=client)
        name = info[1].decode()
        joint_index[name] = index
        link_index[info[12].decode()] = index
        if info[2] != p.JOINT_FIXED:
            movable.append(name)
    p.setJointMotorControlArray(
        body_id, [joint_index[name] for name in movable], p.VELOCITY_CONTROL,
        forces=[0.0] * len(movable), physicsClientId=client,
    )
    return PR2Body(client, body_id, joint_index, link_index, movable)
