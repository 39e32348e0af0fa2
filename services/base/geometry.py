"""Planar poses (x, y, yaw) and their algebra: the base moves in the floor's plane."""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from rosco.frames import Transform


def wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a ∘ b: pose b expressed in frame a, returned in a's parent."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2])])


def inverse(a: np.ndarray) -> np.ndarray:
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([-c * a[0] - s * a[1], s * a[0] - c * a[1], wrap(-a[2])])


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """b in a's frame: inverse(a) ∘ b."""
    return compose(inverse(a), b)


def transform_points(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 2) in pose's frame -> its parent frame."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return points @ np.array([[c, s], [-s, c]]) + pose[:2]


def from_transform(t: Transform) -> np.ndarray:
    """A 3D transform projected onto the floor: its origin's x, y and where its x axis points."""
    axis = t.rotation.apply([1.0, 0.0, 0.0])
    if math.hypot(axis[0], axis[1]) < 1e-6:
        raise ValueError("the pose's x axis points straight up or down: it has no heading on the floor")
    return np.array([t.translation[0], t.translation[1], math.atan2(axis[1], axis[0])])


def to_transform(pose: np.ndarray) -> Transform:
    return Transform(np.array([pose[0], pose[1], 0.0]), Rotation.from_euler("z", pose[2]))
