"""Where the base is on the map: odometry for the motion, the laser against the map for the drift.

Each scan is aligned to the map's signed distance field (a likelihood field, as in AMCL's
laser model) by Gauss-Newton, starting from the odometry's prediction: the beam end points
slide down the field's gradient until they lie on the mapped surfaces. A robust (Huber)
weight and a cut-off keep unmapped things (an open drawer, a person's legs) from pulling the
estimate. After an initial pose, or when the matches turn poor, a correlative search over a
window of poses finds the basin first. The correction is kept as map -> odom, like ROS
localizers, so odometry stays smooth and the map frame absorbs its drift; while tracking, each
scan moves it half way (odometry drifts slowly, the halving smooths the scans' noise).
"""
from __future__ import annotations

import math
import threading
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from homes.occupancy import OccupancyMap
from services.base import geometry

INLIER_M = 0.05            # a beam end this close to a mapped surface is explained by the map
HUBER_M = 0.03
OUTLIER_M = 0.30           # farther than this from every surface: something unmapped, ignored
MAX_BEAMS = 160            # beams used per scan (evenly spread): plenty, and cheap
ITERATIONS = 12
PRIOR_SIGMA_XY_M = 0.10    # how far one scan may move the estimate from odometry's prediction
PRIOR_SIGMA_YAW = 0.10
MIN_INLIER_FRACTION = 0.5  # below this a match is not trusted
SMOOTHING = 0.5            # share of each scan's correction applied (1: trust every scan fully)
SEARCH_STEP_M = 0.04
SEARCH_STEP_RAD = math.radians(2.0)
SEARCH_CANDIDATES_PER_YAW = 3
SEARCH_REFINED = 8
ODOM_HISTORY_S = 5.0
# A base at rest: after SETTLE_SCANS matched scans with odometry within these of where it
# stopped, the smoothed correction has settled (0.5^10), and the estimate holds without
# matching until odometry moves or a new initial pose comes, as AMCL holds between its
# update_min_d / update_min_a.
STILL_M, STILL_RAD = 1e-3, math.radians(0.1)
SETTLE_SCANS = 10


@dataclass
class Match:
    pose: np.ndarray              # base_footprint in map
    inlier_fraction: float
    rms_m: float                  # of the inliers' distances
    beams: int


class ScanMatcher:
    """Aligns beam end points (base frame) to the map's laser surfaces."""

    def __init__(self, grid: OccupancyMap) -> None:
        self.grid = grid
        self.sdf = grid.signed_distance()
        self._rows, self._cols = self.sdf.shape

    def distance(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bilinear signed distance at world points (N, 2), its gradient (N, 2), and which lie on the map."""
        res = self.grid.resolution
        u = (points[:, 0] - self.grid.origin[0]) / res - 0.5
        v = (points[:, 1] - self.grid.origin[1]) / res - 0.5
        c0, r0 = np.floor(u).astype(int), np.floor(v).astype(int)
        valid = (c0 >= 0) & (r0 >= 0) & (c0 < self._cols - 1) & (r0 < self._rows - 1)
        c0, r0 = np.clip(c0, 0, self._cols - 2), np.clip(r0, 0, self._rows - 2)
        fu, fv = u - c0, v - r0
        d00, d01 = self.sdf[r0, c0], self.sdf[r0, c0 + 1]
        d10, d11 = self.sdf[r0 + 1, c0], self.sdf[r0 + 1, c0 + 1]
        lower, upper = d00 + fu * (d01 - d00), d10 + fu * (d11 - d10)
        d = lower + fv * (upper - lower)
        gx = ((1 - fv) * (d01 - d00) + fv * (d11 - d10)) / res
        gy = (upper - lower) / res
        return d, np.stack([gx, gy], axis=1), valid

    def score(self, points: np.ndarray, pose: np.ndarray) -> tuple[float, float]:
        """(inlier fraction, rms of inliers) of base-frame points at a map pose."""
        d, _, valid = self.distance(geometry.transform_points(pose, points))
        inliers = valid & (np.abs(d) < INLIER_M)
        rms = float(np.sqrt(np.mean(d[inliers] ** 2))) if inliers.any() else math.inf
        return float(inliers.sum()) / max(len(points), 1), rms

    def refine(self, points: np.ndarray, guess: np.ndarray,
               prior: np.ndarray | None = None) -> Match:
        """Gauss-Newton from `guess`, held to `prior` (odometry's prediction) with a weak spring."""
        prior = guess if prior is None else prior
        pose = guess.astype(float).copy()
        info_prior = np.diag([1 / PRIOR_SIGMA_XY_M ** 2, 1 / PRIOR_SIGMA_XY_M ** 2, 1 / PRIOR_SIGMA_YAW ** 2])
        sigma2 = HUBER_M ** 2
        for _ in range(ITERATIONS):
            c, s = math.cos(pose[2]), math.sin(pose[2])
            world = geometry.transform_points(pose, points)
            d, grad, valid = self.distance(world)
            use = valid & (np.abs(d) < OUTLIER_M)
            if use.sum() < 10:
                break
            r, g, pts = d[use], grad[use], points[use]
            weight = np.minimum(1.0, HUBER_M / np.maximum(np.abs(r), 1e-9))
            dtheta = g[:, 0] * (-s * pts[:, 0] - c * pts[:, 1]) + g[:, 1] * (c * pts[:, 0] - s * pts[:, 1])
            jac = np.column_stack([g[:, 0], g[:, 1], dtheta])
            wj = jac * (weight / sigma2)[:, None]
            error = pose - prior
            error[2] = geometry.wrap(error[2])
            hessian = jac.T @ wj + info_prior
            gradient = wj.T @ r + info_prior @ error
            step = -np.linalg.solve(hessian, gradient)
            pose += step
            pose[2] = geometry.wrap(pose[2])
            if np.hypot(step[0], step[1]) < 1e-4 and abs(step[2]) < 1e-4:
                break
        fraction, rms = self.score(points, pose)
        return Match(pose, fraction, rms, len(points))

    def cost(self, points: np.ndarray, pose: np.ndarray) -> float:
        """Mean robust (Huber) cost of the points at a pose; points off every surface cost the most."""
        d, _, valid = self.distance(geometry.transform_points(pose, points))
        a = np.where(valid, np.minimum(np.abs(d), OUTLIER_M), OUTLIER_M)
        huber = np.where(a < HUBER_M, 0.5 * a ** 2, HUBER_M * (a - 0.5 * HUBER_M))
        return float(np.mean(huber))

    def search(self, points: np.ndarray, guess: np.ndarray, radius_m: float, radius_rad: float) -> Match:
        """Correlative search: the best-scoring poses on a lattice around `guess`, refined; the best fit wins.

        Several candidates are refined, not only the top one: where a scan sees few surfaces across
        a direction, lattice poses slid along it can score as well as the true one.
        """
        offsets = np.arange(-radius_m, radius_m + 1e-9, SEARCH_STEP_M)
        turns = np.arange(-radius_rad, radius_rad + 1e-9, SEARCH_STEP_RAD)
        dx, dy = np.meshgrid(offsets, offsets)
        shifts = np.stack([dx.ravel(), dy.ravel()], axis=1)
        candidates: list[tuple[float, np.ndarray]] = []
        for turn in turns:
            yaw = guess[2] + turn
            rotated = geometry.transform_points(np.array([0.0, 0.0, yaw]), points)
            world = rotated[None, :, :] + (guess[:2] + shifts)[:, None, :]
            d, _, valid = self.distance(world.reshape(-1, 2))
            d = d.reshape(len(shifts), len(points))
            close = valid.reshape(d.shape) & (np.abs(d) < INLIER_M)
            # Closeness-weighted count: ties between lattice neighbours go to the better fit.
            scores = np.where(close, 1.0 - np.abs(d) / INLIER_M, 0.0).sum(axis=1)
            for k in np.argsort(scores)[-SEARCH_CANDIDATES_PER_YAW:]:
                pose = np.array([guess[0] + shifts[k, 0], guess[1] + shifts[k, 1], geometry.wrap(yaw)])
                candidates.append((float(scores[k]), pose))
        candidates.sort(key=lambda c: -c[0])
        refined = [self.refine(points, pose, prior=pose) for _, pose in candidates[:SEARCH_REFINED]]
        return min(refined, key=lambda m: self.cost(points, m.pose))


def scan_points(ranges: np.ndarray, angle_min: float, increment: float, range_min: float,
                range_max: float, laser_in_base: np.ndarray, max_beams: int | None = MAX_BEAMS) -> np.ndarray:
    """Beam end points (N, 2) in the base frame; beams without a return are dropped."""
    ranges = np.asarray(ranges, dtype=float)
    angles = angle_min + increment * np.arange(len(ranges))
    ok = np.isfinite(ranges) & (ranges >= range_min) & (ranges < range_max)
    if max_beams is not None and len(ranges) > max_beams:
        keep = np.zeros(len(ranges), bool)
        keep[np.linspace(0, len(ranges) - 1, max_beams).astype(int)] = True
        ok &= keep
    local = np.stack([ranges[ok] * np.cos(angles[ok]), ranges[ok] * np.sin(angles[ok])], axis=1)
    return geometry.transform_points(laser_in_base, local)


class OdometryHistory:
    """Recent odometry poses, interpolated at any stamp in their span."""

    def __init__(self) -> None:
        self._stamps: deque[float] = deque()
        self._poses: deque[np.ndarray] = deque()
        self._lock = threading.Lock()
        self.velocity = np.zeros(3)     # base frame, as the odometry reports it

    def add(self, stamp: float, pose: np.ndarray, velocity: np.ndarray) -> None:
        with self._lock:
            if self._stamps and stamp < self._stamps[-1]:
                self._stamps.clear()        # the clock went back (a restarted simulator)
                self._poses.clear()
            self._stamps.append(stamp)
            self._poses.append(pose)
            self.velocity = velocity
            while self._stamps and self._stamps[0] < stamp - ODOM_HISTORY_S:
                self._stamps.popleft()
                self._poses.popleft()

    def latest(self) -> tuple[float, np.ndarray] | None:
        with self._lock:
            return (self._stamps[-1], self._poses[-1]) if self._stamps else None

    def at(self, stamp: float) -> np.ndarray | None:
        """The pose at `stamp`, or None when the history does not span it yet."""
        with self._lock:
            if not self._stamps or stamp > self._stamps[-1] + 1e-6 or stamp < self._stamps[0]:
                return None
            i = next(k for k in range(len(self._stamps) - 1, -1, -1) if self._stamps[k] <= stamp)
            if i == len(self._stamps) - 1:
                return self._poses[i].copy()
            t0, t1 = self._stamps[i], self._stamps[i + 1]
            a, b = self._poses[i], self._poses[i + 1]
            w = (stamp - t0) / (t1 - t0) if t1 > t0 else 0.0
            return np.array([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]),
                             geometry.wrap(a[2] + w * geometry.wrap(b[2] - a[2]))])


@dataclass
class Estimate:
    pose: np.ndarray              # base_footprint in map, at `stamp`
    stamp: float
    inlier_fraction: float
    sigma_xy: float
    sigma_yaw: float
    lost: bool


class Localizer:
    """Keeps map -> odom from scans and odometry; thread-safe."""

    def __init__(self, grid: OccupancyMap, odometry: OdometryHistory) -> None:
        self.matcher = ScanMatcher(grid)
        self.odometry = odometry
        self._lock = threading.Lock()
        self._map_to_odom: np.ndarray | None = None
        self._search: tuple[float, float] | None = None   # window (m, rad) for the next scan
        self._poor = 0
        self._rest: tuple[np.ndarray, int] | None = None    # odometry where the base stopped, scans since
        self._not_before = -math.inf     # scans taken before the newest initial pose show another place
        self.estimate: Estimate | None = None

    def _holds(self, odom: np.ndarray, search: tuple[float, float] | None) -> bool:
        """At rest and settled: no match needed for this scan."""
        with self._lock:
            rest = self._rest
        return (search is None and rest is not None and rest[1] >= SETTLE_SCANS and self.estimate is not None
                and not self.estimate.lost and _within(odom, rest[0]))

    def _note_rest(self, odom: np.ndarray) -> None:
        """(lock held) Counts matched scans taken where odometry stopped."""
        if self._rest is not None and _within(odom, self._rest[0]):
            self._rest = (self._rest[0], self._rest[1] + 1)
        else:
            self._rest = (odom, 0)

    def set_pose(self, pose: np.ndarray, stamp: float, sigma_xy: float, sigma_yaw: float) -> bool:
        """The base is at `pose` (map) at `stamp`, give or take the sigmas: search around it next."""
        odom = self.odometry.at(stamp)
        if odom is None:
            latest = self.odometry.latest()
            if latest is None:
                return False
            odom = latest[1]
        self.set_map_to_odom(geometry.compose(pose, geometry.inverse(odom)), sigma_xy, sigma_yaw, since=stamp)
        return True

    def set_map_to_odom(self, correction: np.ndarray, sigma_xy: float, sigma_yaw: float,
                        since: float = -math.inf) -> None:
        """Where odometry's origin lies on the map (e.g. the start pose), searched around next; scans
        taken before `since` are ignored (the robot may have been carried since: `rosco sim place`)."""
        with self._lock:
            self._map_to_odom = np.asarray(correction, float)
            self._not_before = since
            self._search = (min(max(3 * sigma_xy, 0.08), 0.5), min(max(3 * sigma_yaw, 0.05), 0.6))
            self._poor, self._rest = 0, None

    @property
    def map_to_odom(self) -> np.ndarray | None:
        with self._lock:
            return None if self._map_to_odom is None else self._map_to_odom.copy()

    def pose_now(self) -> np.ndarray | None:
        """base_footprint in map from the newest odometry."""
        latest = self.odometry.latest()
        correction = self.map_to_odom
        if latest is None or correction is None:
            return None
        return geometry.compose(correction, latest[1])

    def update(self, points: np.ndarray, stamp: float) -> Estimate | None:
        """One scan (end points in the base frame, taken at `stamp`)."""
        odom = self.odometry.at(stamp)
        with self._lock:
            correction, search, not_before = self._map_to_odom, self._search, self._not_before
        if odom is None or correction is None or len(points) < 20 or stamp < not_before:
            return None
        predicted = geometry.compose(correction, odom)
        if self._holds(odom, search):
            self.estimate = replace(self.estimate, pose=predicted, stamp=stamp)
            return self.estimate
        if search is not None:
            match = self.matcher.search(points, predicted, *search)
        else:
            match = self.matcher.refine(points, predicted)
        good = match.inlier_fraction >= MIN_INLIER_FRACTION
        with self._lock:
            if self._map_to_odom is not correction:
                return None        # a new initial pose arrived meanwhile
            if good:
                measured = geometry.compose(match.pose, geometry.inverse(odom))
                if search is None:
                    # Odometry drifts slowly: averaging the scans' corrections smooths their noise.
                    step = measured - correction
                    step[2] = geometry.wrap(step[2])
                    measured = correction + SMOOTHING * step
                    measured[2] = geometry.wrap(measured[2])
                self._map_to_odom = measured
                self._search, self._poor = None, 0
                self._note_rest(odom)
            else:
                self._poor, self._rest = self._poor + 1, None
                if self._poor >= 10 and self._search is None:
                    self._search = (0.3, 0.3)      # lost the basin: look around once
            lost = self._poor >= 20
        pose = geometry.compose(self._map_to_odom, odom) if good else predicted
        # A rough 1-sigma from the fit: the inliers' spread over the square root of their count.
        inliers = max(match.inlier_fraction * match.beams, 1.0)
        sigma_xy = (match.rms_m if math.isfinite(match.rms_m) else OUTLIER_M) / math.sqrt(inliers) * 3
        self.estimate = Estimate(pose, stamp, match.inlier_fraction, sigma_xy, sigma_xy / 2.0, lost)
        return self.estimate


def _within(odom: np.ndarray, rest: np.ndarray) -> bool:
    return bool(np.hypot(*(odom[:2] - rest[:2])) <= STILL_M and abs(geometry.wrap(odom[2] - rest[2])) <= STILL_RAD)
