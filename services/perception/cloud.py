"""Point clouds from registered RGB-D images, and a fast wire format for them.

Clouds travel as encoded `point_cloud_t` bytes. lcm-gen's Python packs and unpacks such arrays
one point at a time (~0.2 s for 77,000 points); `encode_cloud` / `decode_cloud` write and read
the very same bytes with numpy in a few milliseconds, and `point_cloud_t.decode` still reads
them (lcm-spy, other languages).
"""
from __future__ import annotations

import struct
from io import BytesIO

import numpy as np
from lcmtypes import header_t, point_cloud_t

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


def encode_cloud(header: header_t, xyz: np.ndarray, rgb: np.ndarray) -> bytes:
    """The bytes point_cloud_t.encode() would make of these points."""
    buf = BytesIO()
    buf.write(point_cloud_t._get_packed_fingerprint())
    header._encode_one(buf)
    buf.write(struct.pack(">i", len(xyz)))
    buf.write(np.ascontiguousarray(xyz, dtype=">f4").tobytes())
    buf.write(np.ascontiguousarray(rgb, dtype=np.uint8).tobytes())
    return buf.getvalue()


def decode_cloud(data: bytes) -> tuple[header_t, np.ndarray, np.ndarray]:
    """(header, XYZ float32 N x 3, RGB uint8 N x 3) of an encoded point_cloud_t."""
    buf = BytesIO(data)
    if buf.read(8) != point_cloud_t._get_packed_fingerprint():
        raise ValueError("not an encoded point_cloud_t")
    header = header_t._decode_one(buf)
    (n,) = struct.unpack(">i", buf.read(4))
    if n < 0 or len(data) - buf.tell() != 15 * n:
        raise ValueError(f"a point_cloud_t of {n} points cannot be {len(data)} bytes long")
    xyz = np.frombuffer(buf.read(12 * n), dtype=">f4").reshape(n, 3).astype(np.float32)
    rgb = np.frombuffer(buf.read(3 * n), dtype=np.uint8).reshape(n, 3)
    return header, xyz, rgb
