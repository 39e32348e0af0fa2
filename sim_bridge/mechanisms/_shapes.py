"""Building blocks shared by the home's mechanism kinds.

Compound primitive shapes, articulated bodies on a fixed base, joint friction and limits, and
the snap-action detent of the bistable switches. Every call names the mechanism's physics
client, because the bridge may run several.
"""
from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass
from typing import Any, Sequence

import pybullet as p
from pydantic import Field, ValidationInfo, field_validator

from rosco.schema import StrictModel
from sim_bridge.world.core import Mechanism
from sim_bridge.world.files import Positive

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
RGBA = tuple[float, float, float, float]

IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)
ALONG_X: Quat = tuple(p.getQuaternionFromEuler([0.0, math.pi / 2, 0.0]))  # a cylinder's z onto x
ALONG_Y: Quat = tuple(p.getQuaternionFromEuler([math.pi / 2, 0.0, 0.0]))  # a cylinder's z onto y

WHITE: RGBA = (0.95, 0.95, 0.93, 1.0)
METAL: RGBA = (0.62, 0.64, 0.67, 1.0)
DARK: RGBA = (0.15, 0.15, 0.16, 1.0)
WOOD: RGBA = (0.55, 0.38, 0.22, 1.0)
LIGHT_WOOD: RGBA = (0.72, 0.55, 0.36, 1.0)

# createVisualShapeArray with per-part colours crashes PyBullet 3.2.7 beyond 16 parts.
MAX_PARTS = 16

SWITCH_INERTIA_KGM2 = 1e-4
SWITCH_DAMPING_NMS = 0.01


@dataclass(frozen=True)
class Part:
    """One primitive of a compound shape, placed in its link's frame.

    A box has `half` extents; a cylinder has `radius` and `length` along its own z.
    """

    geom: int
    xyz: Vec3 = (0.0, 0.0, 0.0)
    half: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    quat: Quat = IDENTITY
    rgba: RGBA = WHITE


def box(half: Vec3, xyz: Vec3, rgba: RGBA = WHITE) -> Part:
    return Part(p.GEOM_BOX, xyz=xyz, half=half, rgba=rgba)


def box_between(lo: Vec3, hi: Vec3, rgba: RGBA = WHITE) -> Part:
    """A box given by two opposite corners, which reads more clearly for panels."""
    half = tuple((b - a) / 2 for a, b in zip(lo, hi))
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi))
    return box(half, centre, rgba)


def cylinder(radius: float, length: float, xyz: Vec3, quat: Quat = IDENTITY,
             rgba: RGBA = METAL) -> Part:
    return Part(p.GEOM_CYLINDER, xyz=xyz, radius=radius, length=length, quat=quat, rgba=rgba)


def compound(client: int, parts: Sequence[Part]) -> tuple[int, int]:
    """(collision, visual) shape ids of the parts as one rigid shape."""
    if not 0 < len(parts) <= MAX_PARTS:
        raise ValueError(f"a compound shape takes 1..{MAX_PARTS} parts, got {len(parts)}")
    kw: dict[str, Any] = dict(
        shapeTypes=[s.geom for s in parts],
        halfExtents=[list(s.half) for s in parts],
        radii=[s.radius for s in parts],
        lengths=[s.length for s in parts],
        physicsClientId=client)
    collision = p.createCollisionShapeArray(
        collisionFramePositions=[list(s.xyz) for s in parts],
        collisionFrameOrientations=[list(s.quat) for s in parts], **kw)
    visual = p.createVisualShapeArray(
        visualFramePositions=[list(s.xyz) for s in parts],
        visualFrameOrientations=[list(s.quat) for s in parts],
        rgbaColors=[list(s.rgba) for s in parts], **kw)
    return collision, visual


@dataclass
class Link:
    """A moving part on a joint whose origin is `xyz` in the base frame (frames not rotated)."""

    parts: list[Part]
    mass: float
    xyz: Vec3
    joint: int
    axis: Vec3
    com: Vec3 = (0.0, 0.0, 0.0)    # centre of mass in the link frame


def articulated(client: int, pose_xyz: Vec3, pose_quat: Quat, base_parts: Sequence[Part],
                links: Sequence[Link] = ()) -> int:
    """A fixed-base body (furniture does not move) with moving links, their motors switched off.

    Self-collision stays off (PyBullet's default for createMultiBody), so a drawer may slide
    inside its own carcass.
    """
    base_col, base_vis = compound(client, base_parts) if base_parts else (-1, -1)
    shapes = [compound(client, link.parts) for link in links]
    body = p.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=base_col, baseVisualShapeIndex=base_vis,
        basePosition=list(pose_xyz), baseOrientation=list(pose_quat),
        linkMasses=[link.mass for link in links],
        linkCollisionShapeIndices=[col for col, _ in shapes],
        linkVisualShapeIndices=[vis for _, vis in shapes],
        linkPositions=[list(link.xyz) for link in links],
        linkOrientations=[list(IDENTITY) for _ in links],
        linkInertialFramePositions=[list(link.com) for link in links],
        linkInertialFrameOrientations=[list(IDENTITY) for _ in links],
        linkParentIndices=[0 for _ in links],
        linkJointTypes=[link.joint for link in links],
        linkJointAxis=[list(link.axis) for link in links],
        physicsClientId=client)
    for joint in range(len(links)):
        friction(client, body, joint, 0.0)
    return body


def friction(client: int, body: int, joint: int, force: float) -> None:
    """Coulomb-like joint friction: a velocity motor holding 0 with at most `force` (N or N·m)."""
    p.setJointMotorControl2(body, joint, p.VELOCITY_CONTROL, targetVelocity=0.0, force=force,
                            physicsClientId=client)


def set_limits(client: int, body: int, joint: int, lower: float, upper: float) -> None:
    """Enforced joint limits (createMultiBody takes none; getJointInfo will not show these)."""
    p.changeDynamics(body, joint, jointLowerLimit=lower, jointUpperLimit=upper,
                     physicsClientId=client)


def joint_position(client: int, body: int, joint: int) -> float:
    return p.getJointState(body, joint, physicsClientId=client)[0]


def link_point(client: int, body: int, link: int, local: Vec3) -> Vec3:
    """A point given in a link's frame, in the world frame, at the current joint positions."""
    state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
    xyz, _ = p.multiplyTransforms(state[4], state[5], local, IDENTITY)
    return tuple(xyz)


def link_direction(client: int, body: int, link: int, local: Vec3) -> Vec3:
    """A direction given in a link's frame, in the world frame."""
    state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
    xyz, _ = p.multiplyTransforms((0.0, 0.0, 0.0), state[5], local, IDENTITY)
    return tuple(xyz)


class SwitchParams(StrictModel):
    """What every bistable switch takes; each kind adds its `style`."""

    controls: str | None = Field(None, description="the name of the room whose light the switch follows")
    lamp: str | None = Field(None, description="a lamp of that room (e.g. floor_lamp) that the switch turns on and "
                                               "off instead of the ceiling light; it adds light to the room")
    actuation_force_n: Positive = Field(3.0, description="the force in N it takes at the press point")
    on: bool = Field(False, description="its state at the start when it controls no room, or a lamp (true or false)")

    @field_validator("controls")
    @classmethod
    def _room(cls, room: str | None, info: ValidationInfo) -> str | None:
        rooms = (info.context or {}).get("rooms")
        if room is not None and rooms is not None and room not in rooms:
            raise ValueError(f"the home has no room '{room}'; name one of its rooms: "
                             f"{', '.join(dict.fromkeys(rooms)) or 'it has none'}")
        return room

    @field_validator("lamp")
    @classmethod
    def _lamp(cls, lamp: str | None, info: ValidationInfo) -> str | None:
        if lamp is not None and info.data.get("controls") is None:
            raise ValueError("a lamp belongs to a room: give `controls: ROOM` as well")
        return lamp


class BistableSwitch(Mechanism):
    """A lever or rocker that snaps to either end stop, optionally switching a room's light.

    The detent is a position motor aimed at the nearer end stop with a small force cap: pushed
    past the centre, the switch is carried to the other stop and stays there; pushed less, it
    returns. "On" is the positive end (lever up, rocker top pressed). Params: SwitchParams.
    """

    JOINT = 0
    params: SwitchParams
    body: int
    throw_rad: float                 # each end stop is at ±throw_rad
    # Where and which way to press to turn it "on" / "off": (point, direction) in the link frame.
    press_local: dict[str, tuple[Vec3, Vec3]]
    press_arm_m: float               # lever arm of the press points about the hinge

    @abstractmethod
    def _make_body(self) -> None:
        """Build the plate and the moving part; set body, throw_rad, press_local, press_arm_m."""

    def build(self) -> None:
        self.controls = self.params.controls
        force = self.params.actuation_force_n
        self._make_body()
        self.bodies.append(self.body)
        self.detent_torque_nm = force * self.press_arm_m
        c = self.ctx.client
        # The snap mechanism's inertia and damping, far above a bare 10 g lever's: a realistic
        # switch speed (~6 rad/s) and a clean stop at its limit at 240 Hz.
        p.changeDynamics(self.body, self.JOINT, localInertiaDiagonal=[SWITCH_INERTIA_KGM2] * 3,
                         jointDamping=SWITCH_DAMPING_NMS, physicsClientId=c)
        set_limits(c, self.body, self.JOINT, -self.throw_rad, self.throw_rad)
        on = self._light() if self.controls else self.params.on
        p.resetJointState(self.body, self.JOINT, self.throw_rad if on else -self.throw_rad,
                          physicsClientId=c)
        self._side = 0
        self.update(0.0)

    def update(self, dt: float) -> None:
        side = 1 if self.angle() > 0 else -1
        if side == self._side:
            return
        self._side = side
        p.setJointMotorControl2(self.body, self.JOINT, p.POSITION_CONTROL,
                                targetPosition=side * self.throw_rad, force=self.detent_torque_nm,
                                physicsClientId=self.ctx.client)
        if self.controls:
            self._light(side > 0)

    def _light(self, on: bool | None = None) -> bool:
        """The controlled light's state (the room's ceiling light, or its lamp), set when `on` is given."""
        room = self.ctx.home.room(self.controls)
        lamp = self.params.lamp
        if lamp is not None:
            room.lamps[lamp] = room.lamps.get(lamp, self.params.on) if on is None else on
            return room.lamps[lamp]
        if on is not None:
            room.light_on = on
        return room.light_on

    def angle(self) -> float:
        return joint_position(self.ctx.client, self.body, self.JOINT)

    def state(self) -> dict[str, Any]:
        angle = self.angle()
        state: dict[str, Any] = {"on": angle > 0, "angle_rad": angle}
        if self.controls:
            state["controls"] = self.controls
        if self.params.lamp:
            state["lamp"] = self.params.lamp
        return state
