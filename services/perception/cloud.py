"""Point clouds from registered RGB-D images (their wire format is rosco.images')."""
from __future__ import annotations

import numpy as np

from rosco.frames import Transform


def depth_to_points(depth_m: np.ndarray, K: np.ndarray, rgb: np.ndarray,
                    stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """XYZ (N x 3, optical frame) and RGB (N x 3 uint8) of every stride-th pixel with depth."""
    rows, cols = np.mgrid[0:depth_m.shape[0]:stride, 0:depth_m.shape[1]:stride]
    z = depth_m[rows, cols]
    valid = z > 0
    rows, cols, z = rows[valid], cols[valid], z[valid].astype(np.float64)
    xyz = np.column_stack([(cols - K[0, 2]) / K[0, 0] * z, (rows - K[1, 2]) / K[1, 1] * z, z])
    return xyz, np.ascontiguousarray(rgb[rows, cols], dtype=np.uint8)


def cloud_in_frame(depth_m: np.ndarray, K: np.ndarray, rgb: np.ndarray, stride: int,
                   frame_from_camera: Transform) -> tuple[np.ndarray, np.ndarray]:
    """The cloud in another frame, as float32 (what point_cloud_t carries)."""
    xyz, colours = depth_to_points(depth_m, K, rgb, stride)
    return frame_from_camera.apply(xyz).astype(np.float32), colours
