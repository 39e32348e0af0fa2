"""ArUco tags in a camera image, with 6-DoF poses refined by the registered depth.

Corners come from OpenCV's ArUco detector with sub-pixel refinement (a window of 0.8 of the
marker module: cornerSubPix's inward bias is about half that of the default). The pose starts
as solvePnP's IPPE_SQUARE pair of solutions, which nearly coincide for a tag seen head-on (the
lower reprojection error then often picks the flipped one). With depth, a plane fitted to the
depth pixels inside the tag picks the solution whose normal agrees, replaces the normal (many
depth pixels pin it far better than four corners do) and sets the distance along the ray
through the tag's centre; corners alone put a 10 cm tag 5-15 mm too far at 1-2 m. This is
what ar_track_alvar did with the PR2's Kinect.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from rosco.frames import Transform

DICTIONARY = "DICT_4X4_50"
DEFAULT_TAG_SIZE_M = 0.10
CORNER_WINDOW = 0.8             # relativeCornerRefinmentWinSize, in marker modules
PLANE_INSET = 0.8               # fit the plane on the inner 80 % of the tag (its edges mix with the wall)
MIN_PLANE_PIXELS = 20
MAX_PLANE_RMS_M = 0.004         # a flat printed tag; more means an occluder or a bent surface
MAX_NORMAL_DISAGREEMENT_DEG = 25.0
MAX_RANGE_DISAGREEMENT = 0.15   # depth and corners must agree on the distance within 15 %


@dataclass(frozen=True)
class TagPose:
    """One tag in one image: its pose in the camera's optical frame and how it was found."""

    id: int
    in_camera: Transform
    corners: np.ndarray          # 4 x 2 pixels, ArUco order (top-left, top-right, bottom-right, bottom-left)
    side_px: float
    reprojection_error_px: float
    depth_refined: bool


class TagDetector:
    """Finds DICT_4X4_50 tags of one size and estimates their poses."""

    def __init__(self, size_m: float = DEFAULT_TAG_SIZE_M, dictionary: str = DICTIONARY) -> None:
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.relativeCornerRefinmentWinSize = CORNER_WINDOW
        self._detector = cv2.aruco.ArucoDetector(
            cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), params)
        self.size_m = size_m
        h = size_m / 2
        self._square = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)

    def detect(self, rgb: np.ndarray, K: np.ndarray, depth_m: np.ndarray | None = None,
               depth_K: np.ndarray | None = None) -> list[TagPose]:
        """Tags in `rgb` (intrinsics K); `depth_m` (intrinsics depth_K, same optical frame) refines them."""
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self._detector.detectMarkers(gray)
        if ids is None or len(ids) == 0:
            return []
        found = []
        for quad, tag_id in zip(corners, np.ravel(ids)):
            quad = quad.reshape(4, 2).astype(np.float64)
            found.append(self._pose(int(tag_id), quad, K, depth_m, depth_K))
        return found

    def _pose(self, tag_id: int, quad: np.ndarray, K: np.ndarray, depth_m: np.ndarray | None,
              depth_K: np.ndarray | None) -> TagPose:
        _, rvecs, tvecs, errors = cv2.solvePnPGeneric(self._square, quad, K, np.zeros(5),
                                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        candidates = [(Rotation.from_rotvec(np.ravel(r)), np.ravel(t), float(e))
                      for r, t, e in zip(rvecs, tvecs, np.ravel(errors))]
        side_px = float(np.mean(np.linalg.norm(quad - np.roll(quad, -1, axis=0), axis=1)))
        plane = None
        if depth_m is not None:
            depth_K = K if depth_K is None else depth_K
            plane = _tag_plane(depth_m, depth_K, reproject_pixels(quad, K, depth_K))
        if plane is not None:
            refined = _refine_with_plane(candidates, *plane)
            if refined is not None:
                rotation, translation, error = refined
                return TagPose(tag_id, Transform(translation, rotation), quad, side_px, error, True)
        rotation, translation, error = min(candidates, key=lambda c: c[2])
        return TagPose(tag_id, Transform(translation, rotation), quad, side_px, error, False)


def reproject_pixels(pixels: np.ndarray, from_K: np.ndarray, to_K: np.ndarray) -> np.ndarray:
    """Pixels of one camera -> the same rays' pixels in another of the same optical frame."""
    rays = np.linalg.solve(from_K, np.c_[pixels, np.ones(len(pixels))].T)
    projected = to_K @ rays
    return (projected[:2] / projected[2]).T


def _tag_plane(depth_m: np.ndarray, K: np.ndarray, quad: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(a point, the unit normal toward the camera) of the depth pixels inside the tag, if flat."""
    centre = quad.mean(axis=0)
    inner = centre + PLANE_INSET * (quad - centre)
    mask = np.zeros(depth_m.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(inner).astype(np.int32), 1)
    rows, cols = np.nonzero(mask.astype(bool) & (depth_m > 0))
    if len(rows) < MIN_PLANE_PIXELS:
        return None
    z = depth_m[rows, cols].astype(np.float64)
    points = np.column_stack([(cols - K[0, 2]) / K[0, 0] * z, (rows - K[1, 2]) / K[1, 1] * z, z])
    for _ in range(2):   # drop what is not on the tag (a gap at its edge, a finger) and refit
        mean = points.mean(axis=0)
        normal = np.linalg.svd(points - mean)[2][2]
        residual = (points - mean) @ normal
        points = points[np.abs(residual) <= max(3.0 * residual.std(), 0.002)]
        if len(points) < MIN_PLANE_PIXELS:
            return None
    mean = points.mean(axis=0)
    normal = np.linalg.svd(points - mean)[2][2]
    if math.sqrt(np.mean(((points - mean) @ normal) ** 2)) > MAX_PLANE_RMS_M:
        return None
    return mean, (-normal if normal[2] > 0 else normal)


def _refine_with_plane(candidates: list[tuple[Rotation, np.ndarray, float]], point: np.ndarray,
                       normal: np.ndarray) -> tuple[Rotation, np.ndarray, float] | None:
    """The candidate whose normal agrees with the plane, tilted onto it and moved onto it."""
    rotation, translation, error = max(candidates, key=lambda c: c[0].apply([0.0, 0.0, 1.0]) @ normal)
    z = rotation.apply([0.0, 0.0, 1.0])
    if math.degrees(math.acos(np.clip(z @ normal, -1.0, 1.0))) > MAX_NORMAL_DISAGREEMENT_DEG:
        return None
    axis = np.cross(z, normal)
    sin = float(np.linalg.norm(axis))
    if sin > 1e-12:
        rotation = Rotation.from_rotvec(axis / sin * math.asin(min(1.0, sin))) * rotation
    ray = translation / np.linalg.norm(translation)
    distance = float(normal @ point) / float(normal @ ray)
    if abs(distance - np.linalg.norm(translation)) > MAX_RANGE_DISAGREEMENT * np.linalg.norm(translation):
        return None
    return rotation, ray * distance, error
