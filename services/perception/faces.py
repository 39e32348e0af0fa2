"""Faces in the head camera: OpenCV's frontal Haar cascade, placed in 3D by the registered depth.

The cascade finds the face box in the RGB image; the median depth of the box's central part
(cheeks and nose, never the background around the head) gives its distance, and the box's
centre its direction. The largest box is the nearest face: the one to talk to or hand things to.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SCALE_FACTOR = 1.1
MIN_NEIGHBOURS = 5
MIN_FACE_PX = 20               # ~3 m away at 640x480
DEPTH_WINDOW = 0.3             # the central 30 % of the box


@dataclass(frozen=True)
class Face:
    """A face box (x, y, width, height in pixels) and its centre in the optical frame (m)."""

    box: tuple[int, int, int, int]
    in_camera: np.ndarray


class FaceDetector:
    """The Haar cascade, loaded once (it takes ~50 ms)."""

    def __init__(self) -> None:
        self._cascade = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_default.xml")
        if self._cascade.empty():
            raise RuntimeError("OpenCV's haarcascade_frontalface_default.xml did not load "
                               "(opencv-python-headless >= 5 dropped it: install < 5)")

    def detect(self, rgb: np.ndarray, depth_m: np.ndarray, K: np.ndarray) -> list[Face]:
        """Faces with a depth reading, largest (nearest) first."""
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        boxes = self._cascade.detectMultiScale(gray, SCALE_FACTOR, MIN_NEIGHBOURS,
                                               minSize=(MIN_FACE_PX, MIN_FACE_PX))
        faces = []
        for x, y, w, h in sorted((tuple(int(v) for v in b) for b in boxes), key=lambda b: -b[2] * b[3]):
            margin_x, margin_y = w * (1 - DEPTH_WINDOW) / 2, h * (1 - DEPTH_WINDOW) / 2
            patch = depth_m[int(y + margin_y):int(np.ceil(y + h - margin_y)),
                            int(x + margin_x):int(np.ceil(x + w - margin_x))]
            valid = patch[patch > 0]
            if valid.size == 0:
                continue
            z = float(np.median(valid))
            # Pixel (c, r) covers [c - 0.5, c + 0.5]: the box's centre is at x + w/2 - 0.5.
            u, v = x + w / 2 - 0.5, y + h / 2 - 0.5
            faces.append(Face((x, y, w, h), np.array([(u - K[0, 2]) / K[0, 0] * z,
                                                      (v - K[1, 2]) / K[1, 1] * z, z])))
        return faces
