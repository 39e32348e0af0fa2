"""The simulated PR2: one URDF (pr2.urdf) and the names, limits and sensor layouts that go with it.

Everything numeric about the robot's kinematics lives in pr2.urdf; `joint_limits()` reads it back
so that the simulator, the controllers and the tests never carry a second copy of the figures.
Sources: /work/shared/reference/pr2.md (sections cited below).
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

PR2_URDF = Path(__file__).resolve().with_name("pr2.urdf")

_ARM_JOINT_KINDS = (
    "shoulder_pan", "shoulder_lift", "upper_arm_roll", "elbow_flex", "forearm_roll", "wrist_flex", "wrist_roll",
)
SIDES = ("left", "right")
_PREFIX = {"left": "l", "right": "r"}

BASE_FRAME = "base_footprint"
ARM_JOINTS: dict[str, list[str]] = {
    side: [f"{_PREFIX[side]}_{kind}_joint" for kind in _ARM_JOINT_KINDS] for side in SIDES
}
HEAD_JOINTS: list[str] = ["head_pan_joint", "head_tilt_joint"]
TORSO_JOINT = "torso_lift_joint"
# Simplified gripper (see pr2.urdf): two prismatic fingers per hand, gap = sum of the two positions.
FINGER_JOINTS: dict[str, tuple[str, str]] = {
    side: (f"{_PREFIX[side]}_gripper_l_finger_joint", f"{_PREFIX[side]}_gripper_r_finger_joint") for side in SIDES
}
FINGERTIP_LINKS: dict[str, tuple[str, str]] = {
    side: (f"{_PREFIX[side]}_gripper_l_finger_tip_link", f"{_PREFIX[side]}_gripper_r_finger_tip_link")
    for side in SIDES
}
PALM_LINKS: dict[str, str] = {side: f"{_PREFIX[side]}_gripper_palm_link" for side in SIDES}
TOOL_FRAMES: dict[str, str] = {side: f"{_PREFIX[side]}_gripper_tool_frame" for side in SIDES}
ACCELEROMETER_FRAMES: dict[str, str] = {
    side: f"{_PREFIX[side]}_gripper_motor_accelerometer_link" for side in SIDES
}
HEAD_CAMERA_FRAME = "head_mount_kinect_rgb_optical_frame"
HIGH_DEF_CAMERA_FRAME = "head_mount_prosilica_optical_frame"
BASE_LASER_FRAME = "base_laser_link"


def _preset(prefix: str, values: tuple[float, ...]) -> dict[str, float]:
    return {f"{prefix}_{kind}_joint": value for kind, value in zip(_ARM_JOINT_KINDS, values, strict=True)}


# Reference §5 (pr2_tuck_arms_action). All lie within the hard limits; a few lie just outside the
# soft limits, so clamp commands to the hard limits only.
TUCK_PRESETS: dict[str, dict[str, float]] = {
    "l_arm_tucked": _preset("l", (0.06024, 1.248526, 1.789070, -1.683386, -1.7343417, -0.0962141, -0.0864407)),
    "r_arm_tucked": _preset("r", (-0.023593, 1.1072800, -1.5566882, -2.124408, -1.4175, -1.8417, 0.21436)),
    "l_arm_untucked": _preset("l", (0.4, 1.0, 0.0, -2.05, 0.0, -0.1, 0.0)),
    "r_arm_untucked": _preset("r", (-0.4, 1.0, 0.0, -2.05, 0.0, -0.1, 0.0)),
    "r_arm_approach": _preset("r", (0.039, 1.1072, 0.0, -2.067, -1.231, -1.998, 0.369)),
    "r_arm_up_traj": _preset("r", (-0.4, 0.0, 0.0, -2.05, 0.0, -0.1, 0.0)),
}


@dataclass(frozen=True)
class JointLimits:
    """Hard limits of one movable joint as written in pr2.urdf (continuous joints: ±inf)."""

    lower: float
    upper: float
    velocity: float
    effort: float
    continuous: bool

    def clamp(self, position: float) -> float:
        return min(max(position, self.lower), self.upper)


@lru_cache(maxsize=1)
def _parse_joint_limits() -> tuple[tuple[str, JointLimits], ...]:
    limits = []
    for joint in ET.parse(PR2_URDF).getroot().iter("joint"):
        kind = joint.get("type")
        if kind == "fixed":
            continue
        limit = joint.find("limit")
        continuous = kind == "continuous"
        lower = -math.inf if continuous else float(limit.get("lower"))
        upper = math.inf if continuous else float(limit.get("upper"))
        limits.append((joint.get("name"), JointLimits(
            lower, upper, float(limit.get("velocity")), float(limit.get("effort")), continuous)))
    return tuple(limits)


def joint_limits() -> dict[str, JointLimits]:
    """Every movable joint's limits, read from pr2.urdf (the one source of truth), in URDF order."""
    return dict(_parse_joint_limits())


# ---- Fingertip pressure arrays (reference §6b) ----------------------------------------------
# 22 cells per fingertip, in the frame of the *l* fingertip link (x along the finger, -y is the
# grasping face). The r fingertip is the mirror image: negate y and z (see `fingertip_cells`).
# Geometry of the primitive fingertip box (pr2.urdf): x -0.026..0.031, y -0.015..0.007,
# z -0.011..0.011. Cells 7-21 (5 rows along x by 3 columns along z) lie on the inner pad y = -0.015
# exactly as in the reference. The other cells keep the reference's x (and z, where it lies on a
# face) but are moved onto the box surface: sides 1/6 on z = -/+0.011, the front cells 3/4 on
# x = 0.031, the corner cells 2/5 on the front-side edges (x 0.031, z -/+0.011; normal at 45°, the
# box has no chamfer) and the back cell 0 on the outer face y = +0.007 (the reference puts it at
# y -0.004, inside this box).
_EDGE = math.sqrt(0.5)
_FINGERTIP_TABLE_MM = (
    # centre (mm)                 outward normal
    ((25.3, 7.0, 0.0), (0.0, 1.0, 0.0)),          # 0 back (outer) face
    ((12.5, -9.8, -11.0), (0.0, 0.0, -1.0)),      # 1 side
    ((31.0, -10.3, -11.0), (_EDGE, 0.0, -_EDGE)),  # 2 front corner
    ((31.0, -10.3, -3.5), (1.0, 0.0, 0.0)),       # 3 front
    ((31.0, -10.3, 3.5), (1.0, 0.0, 0.0)),        # 4 front
    ((31.0, -10.3, 11.0), (_EDGE, 0.0, _EDGE)),    # 5 front corner
    ((12.5, -9.8, 11.0), (0.0, 0.0, 1.0)),        # 6 side
) + tuple(
    ((x, -15.0, z), (0.0, -1.0, 0.0)) for x in (26.5, 20.5, 14.5, 8.5, 2.5) for z in (5.6, 0.0, -5.6)
)
FINGERTIP_CELLS: np.ndarray = np.array([centre for centre, _ in _FINGERTIP_TABLE_MM]) / 1000.0
FINGERTIP_CELL_NORMALS: np.ndarray = np.array([normal for _, normal in _FINGERTIP_TABLE_MM])
FINGERTIP_PAD_CELLS = range(7, 22)
# Reference §6b `force_per_unit`: the scale of each element's raw value (interpretation UNVERIFIED).
FINGERTIP_FORCE_PER_UNIT: tuple[int, ...] = (600, 400, 600, 600, 600, 600, 400) + (1600,) * 15
_R_TIP_MIRROR = np.array([1.0, -1.0, -1.0])
for _array in (FINGERTIP_CELLS, FINGERTIP_CELL_NORMALS):
    _array.setflags(write=False)


def fingertip_cells(tip_link: str) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres (22, 3) and outward normals (22, 3) in the frame of the named fingertip link."""
    if tip_link.endswith("_l_finger_tip_link"):
        return FINGERTIP_CELLS, FINGERTIP_CELL_NORMALS
    if tip_link.endswith("_r_finger_tip_link"):
        return FINGERTIP_CELLS * _R_TIP_MIRROR, FINGERTIP_CELL_NORMALS * _R_TIP_MIRROR
    raise ValueError(f"not a fingertip link: {tip_link!r}")


# ---- PyBullet -------------------------------------------------------------------------------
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
        import pybullet as p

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
    import pybullet as p  # here, so the services' kinematics can use this module without PyBullet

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
