"""The PR2's description: pr2.urdf and everything derived from it, as ROS's pr2_description.

Both the simulator and the controllers read the robot from here, so there is one URDF and one
parser: a cached Pinocchio model. Joint names, limits, links and the joint tree are read off that
model; nothing here retypes a number the URDF holds. What the URDF cannot say lives here too:
the tuck and ready presets and the fingertip pressure-cell layout (docs/pr2.md).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Mapping

import numpy as np
import pinocchio as pin

PR2_URDF = Path(__file__).resolve().with_name("pr2.urdf")
SIDES = ("left", "right")
_PREFIX = {"left": "l", "right": "r"}


@lru_cache(maxsize=1)
def model() -> pin.Model:
    """The kinematic model of pr2.urdf, fixed base, rooted at base_footprint (built once)."""
    return pin.buildModelFromUrdf(str(PR2_URDF))


def geometry_model(kind: pin.GeometryType = pin.GeometryType.COLLISION) -> pin.GeometryModel:
    """A fresh geometry model of pr2.urdf (callers add their own collision pairs to it)."""
    return pin.buildGeomFromUrdf(model(), str(PR2_URDF), kind)


def _movable_joints() -> list[str]:
    return [model().names[j] for j in range(1, model().njoints)]


def _arm_joints(side: str) -> list[str]:
    arm = re.compile(rf"^{_PREFIX[side]}_(shoulder|upper_arm|elbow|forearm|wrist)_[a-z_]+_joint$")
    return [name for name in _movable_joints() if arm.match(name)]


def _side_names(pattern: str) -> dict[str, str]:
    return {side: pattern.format(s=_PREFIX[side]) for side in SIDES}


def _frame(name: str) -> str:
    if not model().existFrame(name):
        raise RuntimeError(f"{PR2_URDF}: no frame '{name}' (the description's names and the URDF disagree)")
    return name


ARM_JOINTS: dict[str, list[str]] = {side: _arm_joints(side) for side in SIDES}
HEAD_JOINTS: list[str] = [_frame("head_pan_joint"), _frame("head_tilt_joint")]
TORSO_JOINT = _frame("torso_lift_joint")
# Simplified gripper (pr2.urdf): two prismatic fingers per hand, gap = sum of the two positions.
FINGER_JOINTS: dict[str, tuple[str, str]] = {
    side: tuple(n for n in _movable_joints() if n.startswith(f"{_PREFIX[side]}_gripper_")) for side in SIDES
}
FINGERTIP_LINKS: dict[str, tuple[str, str]] = {
    side: (_frame(f"{_PREFIX[side]}_gripper_l_finger_tip_link"), _frame(f"{_PREFIX[side]}_gripper_r_finger_tip_link"))
    for side in SIDES
}
PALM_LINKS = {side: _frame(name) for side, name in _side_names("{s}_gripper_palm_link").items()}
TOOL_FRAMES = {side: _frame(name) for side, name in _side_names("{s}_gripper_tool_frame").items()}
ACCELEROMETER_FRAMES = {side: _frame(name)
                        for side, name in _side_names("{s}_gripper_motor_accelerometer_link").items()}
BASE_FRAME = _frame("base_footprint")
HEAD_CAMERA_FRAME = _frame("head_mount_kinect_rgb_optical_frame")
HIGH_DEF_CAMERA_FRAME = _frame("head_mount_prosilica_optical_frame")
BASE_LASER_FRAME = _frame("base_laser_link")


@dataclass(frozen=True)
class JointLimits:
    """Hard limits of one movable joint as pr2.urdf gives them (continuous joints: ±inf)."""

    lower: float
    upper: float
    velocity: float
    effort: float
    continuous: bool

    def clamp(self, position: float) -> float:
        return min(max(position, self.lower), self.upper)


@lru_cache(maxsize=1)
def _limits() -> tuple[tuple[str, JointLimits], ...]:
    m = model()
    out = []
    for j in range(1, m.njoints):
        joint = m.joints[j]
        continuous = joint.nq == 2  # Pinocchio stores an unbounded revolute joint as (cos, sin)
        lower = -math.inf if continuous else float(m.lowerPositionLimit[joint.idx_q])
        upper = math.inf if continuous else float(m.upperPositionLimit[joint.idx_q])
        out.append((m.names[j], JointLimits(lower, upper, float(m.velocityLimit[joint.idx_v]),
                                            float(m.effortLimit[joint.idx_v]), continuous)))
    return tuple(out)


def joint_limits() -> dict[str, JointLimits]:
    """Every movable joint's limits, from the model, in the model's (depth-first) order."""
    return dict(_limits())


@lru_cache(maxsize=1)
def _slots() -> dict[str, tuple[int, int, int]]:
    """Each movable joint's (idx_q, idx_v, nq) in model()."""
    m = model()
    return {m.names[j]: (m.joints[j].idx_q, m.joints[j].idx_v, m.joints[j].nq) for j in range(1, m.njoints)}


def configuration(positions: Mapping[str, float],
                  rates: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """model()'s q and a v-shaped vector from joint values by name, as joint states give them.

    positions: rad or m; a continuous joint goes in as (cos, sin). rates: per joint, rad/s or m/s
    (or rad/s^2: any quantity Pinocchio lays out like v). Joints left out stay at zero; names the
    model does not have (e.g. a gripper's gap) are ignored.
    """
    slots = _slots()
    q, v = pin.neutral(model()), np.zeros(model().nv)
    for name, value in positions.items():
        slot = slots.get(name)
        if slot is None:
            continue
        iq, _, nq = slot
        if nq == 2:
            q[iq:iq + 2] = math.cos(value), math.sin(value)
        else:
            q[iq] = value
    for name, value in (rates or {}).items():
        if name in slots:
            v[slots[name][1]] = value
    return q, v


@lru_cache(maxsize=1)
def link_names() -> frozenset[str]:
    """Every link of the URDF (Pinocchio's body frames), e.g. for checking frame names."""
    return frozenset(f.name for f in model().frames if f.type == pin.FrameType.BODY)


@lru_cache(maxsize=1)
def joint_tree() -> tuple[tuple[str, str, bool], ...]:
    """(parent link, child link, fixed) of every URDF joint, in the model's frame order.

    In Pinocchio each link is a body frame whose parent is the frame of the joint that carries
    it (a joint or a fixed joint), whose own parent is the parent link's body frame.
    """
    frames = model().frames
    edges = []
    for frame in frames:
        if frame.type != pin.FrameType.BODY or frame.name == BASE_FRAME:
            continue
        joint = frames[frame.parentFrame]
        edges.append((frames[joint.parentFrame].name, frame.name, joint.type == pin.FrameType.FIXED_JOINT))
    return tuple(edges)


def _preset(prefix: str, values: tuple[float, ...]) -> dict[str, float]:
    side = "left" if prefix == "l" else "right"
    return dict(zip(ARM_JOINTS[side], values, strict=True))


# docs/pr2.md §Tuck presets (pr2_tuck_arms_action): shoulder pan to wrist roll. All lie within the hard
# limits; a few lie just outside the soft limits, so clamp commands to the hard limits only.
TUCK_PRESETS: dict[str, dict[str, float]] = {
    "l_arm_tucked": _preset("l", (0.06024, 1.248526, 1.789070, -1.683386, -1.7343417, -0.0962141, -0.0864407)),
    "r_arm_tucked": _preset("r", (-0.023593, 1.1072800, -1.5566882, -2.124408, -1.4175, -1.8417, 0.21436)),
    "l_arm_untucked": _preset("l", (0.4, 1.0, 0.0, -2.05, 0.0, -0.1, 0.0)),
    "r_arm_untucked": _preset("r", (-0.4, 1.0, 0.0, -2.05, 0.0, -0.1, 0.0)),
    "r_arm_approach": _preset("r", (0.039, 1.1072, 0.0, -2.067, -1.231, -1.998, 0.369)),
    "r_arm_up_traj": _preset("r", (-0.4, 0.0, 0.0, -2.05, 0.0, -0.1, 0.0)),
}
# Ready: the arm out in front of its shoulder, gripper forward and level, elbow up: where
# contact motions (swipes, pushes, grasps) start from. The two sides mirror each other.
READY_PRESETS: dict[str, dict[str, float]] = {
    "l_arm_ready": _preset("l", (0.11, 0.72, -0.25, -1.99, 2.62, -1.21, 0.0)),
    "r_arm_ready": _preset("r", (-0.11, 0.72, 0.25, -1.99, -2.62, -1.21, 0.0)),
}


# ---- Fingertip pressure arrays (docs/pr2.md §Fingertip pressure, §Model) -----------------------------------------------
# 22 cells per fingertip, in the frame of the *l* fingertip link (x along the finger, -y is the
# grasping face). The r fingertip is the mirror image: negate y and z (see `fingertip_cells`).
# Geometry of the primitive fingertip box (pr2.urdf): x -0.026..0.031, y -0.015..0.007,
# z -0.011..0.011. Cells 7-21 (5 rows along x by 3 columns along z) lie on the inner pad y = -0.015
# exactly as in the reference layout. The other cells keep the reference's x (and z, where it lies
# on a face) but are moved onto the box surface: sides 1/6 on z = -/+0.011, the front cells 3/4 on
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
# The scale of each element's raw value (pr2 fingertip sensor `force_per_unit`; interpretation unverified).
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
