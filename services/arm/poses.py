"""Poses between the wire, rosco's Transform and Pinocchio's SE3, checked where they come in."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from lcmtypes import pose_t
from rosco.frames import Transform
from services.arm.trajectory import GoalError


def se3(t: Transform) -> pin.SE3:
    return pin.SE3(t.rotation.as_matrix(), np.asarray(t.translation, dtype=float))


def transform(pose: pin.SE3) -> Transform:
    return Transform.from_matrix(pose.homogeneous)


def pose_transform(pose: pose_t, what: str) -> Transform:
    """A wire pose as a Transform; a zero or non-finite quaternion is refused, others normalized."""
    xyz, quat = np.array(pose.position, dtype=float), np.array(pose.orientation, dtype=float)
    if not (np.all(np.isfinite(xyz)) and np.all(np.isfinite(quat))):
        raise GoalError(f"{what}: the pose has a non-finite number")
    if np.linalg.norm(quat) < 1e-6:
        raise GoalError(f"{what}: orientation (0, 0, 0, 0) is not a rotation; the identity is (0, 0, 0, 1)")
    return Transform.from_xyz_quat(xyz, quat / np.linalg.norm(quat))
