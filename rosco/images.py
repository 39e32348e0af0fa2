"""Camera images on LCM: JPEG colour and 16-bit PNG depth, as every camera reader decodes them.

The codecs sit in the backbone, beside the message types, because the simulator encodes and
every process that reads a camera (perception, the learner, the studio) decodes, and none of
them should import another to read a picture.
"""
from __future__ import annotations

import struct
from io import BytesIO

import cv2
import numpy as np

from lcmtypes import header_t, point_cloud_t


def encode_rgb(rgb: np.ndarray, quality: int = 85) -> bytes:
    """JPEG bytes of an RGB image."""
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("cannot encode the image as JPEG")
    return data.tobytes()


def decode_rgb(data: bytes) -> np.ndarray:
    """An RGB uint8 image from JPEG (or PNG) bytes."""
    bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError("not a decodable image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def encode_depth(depth_m: np.ndarray, png_level: int = 3) -> bytes:
    """16-bit PNG of depth in millimetres (ROS's 16UC1 convention): 0 = no reading.

    zlib level 3 is the knee here: 640x480 home views take 8-14 ms and 33-56 KiB (a wide view at
    level 1: 6 ms, 65 KiB; level 6: 20 ms, 43 KiB).
    """
    depth = np.nan_to_num(np.asarray(depth_m, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    mm = np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16)
    ok, data = cv2.imencode(".png", mm, [cv2.IMWRITE_PNG_COMPRESSION, png_level])
    if not ok:
        raise ValueError("cannot encode the depth image as PNG")
    return data.tobytes()


def decode_depth(data: bytes) -> np.ndarray:
    """Depth in metres (float32, 0 = no reading) from a 16-bit millimetre PNG."""
    mm = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    if mm is None or mm.dtype != np.uint16 or mm.ndim != 2:
        raise ValueError("not a 16-bit single-channel PNG")
    return mm.astype(np.float32) / 1000.0


# Clouds travel as encoded `point_cloud_t` bytes. lcm-gen's Python packs and unpacks such arrays
# one point at a time (~0.2 s for 77,000 points); these write and read the very same bytes with
# numpy in a few milliseconds, and `point_cloud_t.decode` still reads them (lcm-spy, other languages).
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
