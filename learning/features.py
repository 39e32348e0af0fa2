"""The learner's image features: candidate 3D points, their multi-scale patches, a PCA basis.

Thesis §5.2.4.2 and SPEC §7: candidates are drawn from the point cloud around a reference point
with a Gaussian prior, projected into the high-resolution image, and described by square
patches of 41, 81, 161 and 321 px (the original code used 61-481), each area-averaged to 31x31,
all three channels scaled to [0, 1] and concatenated (11,532 values). A `FeatureBasis`, fitted
per action on the first large scan, z-scores and reduces them to at most 50 dimensions.

Candidates near the border see the image reflected (cv2.copyMakeBorder, BORDER_REFLECT_101)
instead of being dropped as the original did, so a device at the image's edge still gets them.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import cv2
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from sklearn.decomposition import PCA

from rosco.frames import Transform

PATCH_WINDOWS_PX = (41, 81, 161, 321)   # thesis chapter 5; the original code: 61, 121, 241, 481
PATCH_SIDE_PX = 31
MAX_COMPONENTS = 50
VARIANCE_KEPT = 0.99                    # the original kept 99 % of the variance, capped at 50
STD_FLOOR = 1.0 / 255.0                 # one grey level: a dimension flat on the first scan stays tame


# -- candidates ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Sampling:
    """How candidates are drawn: the original's defaults (σ 0.1 m, 5 mm voxels, 3,000 samples).

    `sigma_m` is one spread or (σx, σy, σz) in the base frame, where x is roughly the depth
    axis (the original's practice spread was (1.0, 0.1, 0.04): any depth, near the point).
    `radius_m` bounds the pool: the original labeled anything past 0.5 m negative untried.
    """

    count: int = 3000
    sigma_m: float | tuple[float, float, float] = 0.1
    radius_m: float = 0.5
    voxel_m: float = 0.005


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """The centroid of the points in each occupied voxel, so a dense patch of the cloud does not
    outweigh a sparse one in the draw (PCL's VoxelGrid, as the original used)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        return points
    cells = np.floor(points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    extent = cells.max(axis=0) + 1
    keys = (cells[:, 0] * extent[1] + cells[:, 1]) * extent[2] + cells[:, 2]
    _, voxel, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.column_stack([np.bincount(voxel, weights=points[:, i], minlength=len(counts)) for i in range(3)])
    return sums / counts[:, None]


def sample_candidates(cloud_base: np.ndarray, reference: np.ndarray, rng: np.random.Generator,
                      sampling: Sampling = Sampling()) -> np.ndarray:
    """Up to `sampling.count` distinct points (k x 3, base frame) of the voxelised cloud within
    `radius_m` of `reference`, drawn without replacement with probability proportional to a
    Gaussian around it, in the order drawn (the likeliest first).

    The draw is the Gumbel top-k trick: adding Gumbel noise to the log weights and keeping the
    k largest is exactly sequential weighted sampling without replacement, in one vectorised
    step and without underflow for points many sigmas out.
    """
    cloud = np.asarray(cloud_base, dtype=np.float64).reshape(-1, 3)
    reference = np.asarray(reference, dtype=np.float64).reshape(3)
    cloud = cloud[np.isfinite(cloud).all(axis=1)]
    near = cloud[np.sum((cloud - reference) ** 2, axis=1) <= sampling.radius_m ** 2]
    pool = voxel_downsample(near, sampling.voxel_m)   # centroids of points in a ball stay in it
    k = min(sampling.count, len(pool))
    if k == 0:
        return np.empty((0, 3))
    sigma = np.broadcast_to(np.asarray(sampling.sigma_m, dtype=np.float64), (3,))
    log_weight = -0.5 * np.sum(((pool - reference) / sigma) ** 2, axis=1)
    keys = log_weight + rng.gumbel(size=len(pool))
    chosen = np.argpartition(-keys, k - 1)[:k]
    return pool[chosen[np.argsort(-keys[chosen])]]


# -- projection ------------------------------------------------------------------------------

def project_points(points_base: np.ndarray, K: np.ndarray, base_from_camera: Transform,
                   image_size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (m x 2, u right, v down) of the points in front of the camera whose nearest pixel
    is in the image (width, height), and their indices into `points_base`.

    `base_from_camera` is the optical frame's pose (z forward, x right, y down) and K its
    pinhole intrinsics, as camera_info carries them: pixel centres at integer coordinates.
    """
    width, height = image_size
    in_camera = base_from_camera.inverse().apply(np.asarray(points_base, dtype=np.float64).reshape(-1, 3))
    homogeneous = in_camera @ np.asarray(K, dtype=np.float64).T
    depth = homogeneous[:, 2]
    in_front = depth > 1e-9
    uv = homogeneous[:, :2] / np.where(in_front, depth, 1.0)[:, None]
    inside = (in_front & (uv[:, 0] >= -0.5) & (uv[:, 0] < width - 0.5)
              & (uv[:, 1] >= -0.5) & (uv[:, 1] < height - 0.5))
    return uv[inside], np.flatnonzero(inside)


# -- patches ---------------------------------------------------------------------------------

def patch_features(image: np.ndarray, pixels: np.ndarray, windows_px: tuple[int, ...] = PATCH_WINDOWS_PX,
                   side_px: int = PATCH_SIDE_PX) -> np.ndarray:
    """One row per pixel (u, v) of a uint8 image: a square window per scale around it, area-averaged
    to side x side (cv2.resize INTER_AREA), all channels, divided by 255, concatenated scale by
    scale, each row-major (height, width, channel): n x len(windows)·side²·channels float32,
    11,532 values for the defaults on colour.

    Each scale is one resize of the whole reflected image by side/window: a pyramid level whose
    pixels are the windows' cells, on a grid anchored at the image's corner. A patch is the
    side x side block of it nearest the pixel, so its window is centred within half a cell
    (window / 2·side px: 0.7 px at 41, 5 px at 321) and a window starting at a multiple of its
    size is exactly the crop's resize. That makes 3,000 candidates four resizes and one gather
    instead of 12,000 crops and resizes, and a candidate's patch a function of its pixel alone.
    """
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise ValueError(f"patches are cut from uint8 images, not {image.dtype}")
    if min(windows_px) < side_px:
        raise ValueError(f"windows of {min(windows_px)} px are smaller than the {side_px} px patch")
    height, width = image.shape[:2]
    largest = max(windows_px)
    if largest >= min(height, width):
        raise ValueError(f"a {largest} px window cannot be reflected in a {width}x{height} image")
    pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    centres = np.column_stack([np.clip(np.rint(pixels[:, 1]), 0, height - 1),
                               np.clip(np.rint(pixels[:, 0]), 0, width - 1)]) + 0.5     # (row, col)
    padded = cv2.copyMakeBorder(image, largest, largest, largest, largest, cv2.BORDER_REFLECT_101)
    channels = 1 if image.ndim == 2 else image.shape[2]
    out = np.empty((len(pixels), len(windows_px), side_px, side_px * channels), dtype=np.float32)
    for s, window in enumerate(windows_px):
        # A border of exactly one window (side cells) keeps the level's grid on the image's
        # corner, and holds half a window, the half-cell snap and a partial last cell. The level
        # is rounded to whole grey levels, as the original's 8-bit resize was.
        margin = largest - window
        view = padded[margin:padded.shape[0] - margin, margin:padded.shape[1] - margin]
        level = cv2.resize(view, None, fx=side_px / window, fy=side_px / window, interpolation=cv2.INTER_AREA)
        # Every side x side block, as a view of rows of side·channels values: one copy per patch,
        # ten times faster than indexing each cell.
        blocks = sliding_window_view(level.reshape(level.shape[0], -1), (side_px, side_px * channels))[:, ::channels]
        first = np.rint((centres - window / 2) * (side_px / window)).astype(np.int64) + side_px
        np.multiply(blocks[first[:, 0], first[:, 1]], np.float32(1.0 / 255.0), out=out[:, s])
    return out.reshape(len(pixels), -1)


@dataclass(frozen=True)
class CandidateFeatures:
    """The candidates of one scan that the image sees: where they are and what they look like."""

    points: np.ndarray      # k x 3, base frame
    pixels: np.ndarray      # k x 2, (u, v) in the image
    features: np.ndarray    # k x d float32, patch_features


def candidate_features(cloud_base: np.ndarray, reference: np.ndarray, image: np.ndarray, K: np.ndarray,
                       base_from_camera: Transform, rng: np.random.Generator,
                       sampling: Sampling = Sampling(),
                       windows_px: tuple[int, ...] = PATCH_WINDOWS_PX) -> CandidateFeatures:
    """One scan's candidates around `reference`, projected into `image` (intrinsics K) and described."""
    points = sample_candidates(cloud_base, reference, rng, sampling)
    pixels, seen = project_points(points, K, base_from_camera, (image.shape[1], image.shape[0]))
    return CandidateFeatures(points[seen], pixels, patch_features(image, pixels, windows_px))


# -- the PCA basis ---------------------------------------------------------------------------

@dataclass(frozen=True)
class FeatureBasis:
    """z-score, PCA and min-max scaling fitted once per action on its first large scan.

    Every later scan is projected with these stored statistics (the original subtracted each
    batch's own mean, which moved the features with what the camera happened to see). Scores
    are scaled to [-1, 1] on the fitting scan, as the original did for its RBF SVM (gamma 0.5).
    """

    mean: np.ndarray                       # d, float32
    std: np.ndarray                        # d, float32, floored
    components: np.ndarray                 # k x d, float32, orthonormal rows
    score_low: np.ndarray                  # k, the fitting scan's smallest score per component
    score_high: np.ndarray                 # k, its largest
    explained_variance_ratio: np.ndarray   # k, of the z-scored features' total variance

    VERSION: ClassVar[int] = 1

    @classmethod
    def fit(cls, features: np.ndarray, max_components: int = MAX_COMPONENTS,
            variance_kept: float = VARIANCE_KEPT, std_floor: float = STD_FLOOR, seed: int = 0) -> "FeatureBasis":
        """The basis of one scan's features (n x d): the fewest components that keep
        `variance_kept`, at most `max_components` (randomized SVD, seeded: refits are identical)."""
        features = np.asarray(features, dtype=np.float32)
        n, d = features.shape
        if n < 2:
            raise ValueError(f"a basis needs at least 2 feature vectors, got {n}")
        mean = features.mean(axis=0)
        std = np.maximum(features.std(axis=0), np.float32(std_floor))
        z = (features - mean) / std
        pca = PCA(n_components=min(max_components, n - 1, d), svd_solver="randomized", random_state=seed).fit(z)
        ratios = pca.explained_variance_ratio_
        k = min(len(ratios), int(np.searchsorted(np.cumsum(ratios), variance_kept)) + 1)
        components = pca.components_[:k].astype(np.float32)
        scores = z @ components.T
        return cls(mean, std, components, scores.min(axis=0), scores.max(axis=0),
                   ratios[:k].astype(np.float64))

    @property
    def n_components(self) -> int:
        return len(self.components)

    def project(self, features: np.ndarray) -> np.ndarray:
        """n x k scores of any scan's features, in [-1, 1] for the fitting scan."""
        features = np.asarray(features, dtype=np.float32)
        if features.ndim != 2 or features.shape[1] != len(self.mean):
            raise ValueError(f"features of shape {features.shape} do not match a basis of {len(self.mean)} values")
        scores = ((features - self.mean) / self.std) @ self.components.T
        span = np.maximum(self.score_high - self.score_low, np.finfo(np.float32).tiny)
        return (2.0 * (scores - self.score_low) / span - 1.0).astype(np.float32)

    def to_arrays(self) -> dict[str, np.ndarray | int]:
        """Plain arrays and the format version, for a database (no pickles)."""
        return {"version": self.VERSION, "mean": self.mean, "std": self.std, "components": self.components,
                "score_low": self.score_low, "score_high": self.score_high,
                "explained_variance_ratio": self.explained_variance_ratio}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray | int]) -> "FeatureBasis":
        """The basis `to_arrays` saved, exactly; a different version or inconsistent shapes are refused."""
        version = int(np.asarray(arrays["version"]))
        if version != cls.VERSION:
            raise ValueError(f"a feature basis of version {version}; this code reads version {cls.VERSION}")
        basis = cls(*(np.asarray(arrays[name]) for name in
                      ("mean", "std", "components", "score_low", "score_high", "explained_variance_ratio")))
        k, d = basis.components.shape
        shapes = [a.shape for a in (basis.mean, basis.std, basis.score_low, basis.score_high,
                                    basis.explained_variance_ratio)]
        if shapes != [(d,), (d,), (k,), (k,), (k,)]:
            raise ValueError(f"inconsistent feature basis arrays: components {k}x{d}, others {shapes}")
        return basis
