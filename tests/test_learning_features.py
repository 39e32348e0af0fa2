"""The learner's features on real renders of the default home: the kitchen light switch seen by
the head cameras from where the robot stands to press it (hi-res colour, Kinect depth ->
cloud), and from a second place a little to the side."""
from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Iterator

import cv2
import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from learning.features import (PATCH_SIDE_PX, PATCH_WINDOWS_PX, FeatureBasis, Sampling, candidate_features,
                               patch_features, project_points, sample_candidates, voxel_downsample)
from rosco.frames import Transform
from services.perception.cloud import cloud_in_frame
from sim_bridge.camera import HEAD_HIRES, HEAD_RGBD, CameraModel, lighting_at, render
from sim_bridge.world.core import Home

FEATURE_SIZE = len(PATCH_WINDOWS_PX) * PATCH_SIDE_PX ** 2 * 3     # 11,532
SWITCH = "kitchen_light"        # on the wall x = 5, facing +x; the robot presses it from 0.6 m


@dataclass
class View:
    """One capture: the optical frame in the base frame, the hi-res image, the registered cloud."""

    base_from_camera: Transform
    world_from_camera: Transform
    hires: np.ndarray
    depth_m: np.ndarray
    cloud: np.ndarray            # N x 3, base frame, one point per depth pixel (row-major)


@dataclass
class Scene:
    client: int
    home: Home
    world_from_base: Transform
    reference: np.ndarray        # 2 cm in front of the switch, base frame
    first: View
    second: View


def look_at(eye: np.ndarray, target: np.ndarray) -> Rotation:
    """The optical frame (x right, y down, z forward) at `eye` looking at `target`, z up."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return Rotation.from_matrix(np.column_stack([x, np.cross(z, x), z]))


def capture(client: int, home: Home, world_from_base: Transform, eye: np.ndarray, target: np.ndarray) -> View:
    base_from_camera = Transform(eye, look_at(eye, target))
    world_from_camera = world_from_base * base_from_camera
    xyz, quat = world_from_camera.translation, world_from_camera.quat
    light = lighting_at(home, xyz)
    hires = render(client, HEAD_HIRES, xyz, quat, light, with_depth=False).rgb
    kinect = render(client, HEAD_RGBD, xyz, quat, light, with_depth=True)
    cloud, _ = cloud_in_frame(kinect.depth_m, HEAD_RGBD.K, kinect.rgb, 1, base_from_camera)
    return View(base_from_camera, world_from_camera, hires, kinect.depth_m, cloud)


@pytest.fixture(scope="module")
def scene() -> Iterator[Scene]:
    client = p.connect(p.DIRECT)
    try:
        home = Home(client, "default")
        switch = np.array(home.mechanisms[SWITCH].pose.xyz)
        world_from_base = Transform(switch + [0.6, 0.0, -switch[2]], Rotation.from_euler("z", np.pi))
        reference = world_from_base.inverse().apply(switch + [0.02, 0.0, 0.0])
        first = capture(client, home, world_from_base, np.array([0.0, 0.0, 1.35]), reference)
        second = capture(client, home, world_from_base, np.array([0.05, 0.15, 1.30]), reference)
        yield Scene(client, home, world_from_base, reference, first, second)
    finally:
        p.disconnect(client)


# -- candidates ------------------------------------------------------------------------------

def voxels_of(points: np.ndarray, voxel_m: float) -> set[tuple[int, int, int]]:
    return set(map(tuple, np.floor(points / voxel_m).astype(int)))


def test_voxel_downsampling_keeps_one_point_per_occupied_voxel(scene: Scene) -> None:
    near = scene.first.cloud[np.linalg.norm(scene.first.cloud - scene.reference, axis=1) < 0.3]
    down = voxel_downsample(near, 0.005)
    assert len(down) < len(near) / 3, (len(down), len(near))
    assert voxels_of(down, 0.005) == voxels_of(near, 0.005)        # each centroid in its own voxel
    assert len(voxels_of(down, 0.005)) == len(down)


def test_candidates_lie_within_the_radius_and_crowd_the_reference(scene: Scene) -> None:
    cloud, reference = scene.first.cloud, scene.reference
    sampling = Sampling(count=3000, sigma_m=0.04, radius_m=0.3)
    pool = voxel_downsample(cloud[np.linalg.norm(cloud - reference, axis=1) <= 0.3], 0.005)
    candidates = sample_candidates(cloud, reference, np.random.default_rng(0), sampling)
    assert candidates.shape == (3000, 3) and len(pool) > 3000
    assert len(np.unique(candidates, axis=0)) == 3000                 # without replacement
    distance = np.linalg.norm(candidates - reference, axis=1)
    assert distance.max() <= 0.3
    assert np.median(distance) < 0.6 * np.median(np.linalg.norm(pool - reference, axis=1))
    # A small draw is a Gaussian on the wall: 2 sigma holds 1 - e^-2 = 86 % of it.
    few = sample_candidates(cloud, reference, np.random.default_rng(1), Sampling(count=200, sigma_m=0.04))
    assert 0.75 < np.mean(np.linalg.norm(few - reference, axis=1) < 0.08) < 0.95
    # Drawn in order, likeliest first; reproducible from the seed; a pool smaller than the count.
    assert np.mean(distance[:300]) < np.mean(distance[-300:])
    again = sample_candidates(cloud, reference, np.random.default_rng(0), sampling)
    assert np.array_equal(again, candidates)
    everything = sample_candidates(cloud, reference, np.random.default_rng(0), Sampling(count=10 ** 6, radius_m=0.3))
    assert len(everything) == len(pool)
    assert sample_candidates(cloud, reference + [0.0, 0.0, 5.0], np.random.default_rng(0)).shape == (0, 3)


def test_an_anisotropic_spread_reaches_along_its_long_axis(scene: Scene) -> None:
    """The original's practice spread (1.0, 0.1, 0.04): wide in depth and across, narrow in height."""
    candidates = sample_candidates(scene.first.cloud, scene.reference, np.random.default_rng(2),
                                   Sampling(count=500, sigma_m=(1.0, 0.1, 0.04)))
    spread = np.std(candidates - scene.reference, axis=0)
    assert spread[1] > 1.8 * spread[2], spread


# -- projection ------------------------------------------------------------------------------

@dataclass
class Marked:
    """The first view again, with a red ball on the wall beside the switch."""

    rgb: np.ndarray
    centre_base: np.ndarray
    ball_pixels: np.ndarray      # rows, cols of its red pixels


@pytest.fixture(scope="module")
def marked(scene: Scene) -> Marked:
    centre_base = scene.reference + [-0.01, 0.12, -0.08]
    shape = p.createVisualShape(p.GEOM_SPHERE, radius=0.01, rgbaColor=[1, 0, 0, 1], physicsClientId=scene.client)
    ball = p.createMultiBody(0, -1, shape, scene.world_from_base.apply(centre_base).tolist(),
                             physicsClientId=scene.client)
    try:
        xyz, quat = scene.first.world_from_camera.translation, scene.first.world_from_camera.quat
        rgb = render(scene.client, HEAD_HIRES, xyz, quat, lighting_at(scene.home, xyz), with_depth=False).rgb
    finally:
        p.removeBody(ball, physicsClientId=scene.client)
    rgb_int = rgb.astype(int)
    red = (rgb_int[:, :, 0] > 80) & (rgb_int[:, :, 1:].max(axis=2) < 30)      # not the brown table
    return Marked(rgb, centre_base, np.array(np.nonzero(red)))


def test_a_marker_lands_on_the_pixel_the_renderer_draws_it_at(scene: Scene, marked: Marked) -> None:
    """The red ball's image centroid is where project_points puts its centre."""
    rows, cols = marked.ball_pixels
    assert len(rows) > 100
    pixels, kept = project_points(marked.centre_base[None], HEAD_HIRES.K, scene.first.base_from_camera, (1280, 960))
    assert kept.tolist() == [0]
    assert np.linalg.norm(pixels[0] - [cols.mean(), rows.mean()]) < 0.3, (pixels[0], cols.mean(), rows.mean())


def test_cloud_points_project_back_onto_their_depth_pixels(scene: Scene) -> None:
    """Each depth pixel's point lands on that pixel in the Kinect image and on the registered one
    (twice the resolution, same optical frame) in the hi-res image."""
    view = scene.first
    rows, cols = np.nonzero(view.depth_m > 0)
    pick = np.random.default_rng(3).choice(len(rows), 2000, replace=False)
    points = view.cloud[pick]
    for model, expected in ((HEAD_RGBD, np.column_stack([cols[pick], rows[pick]])),
                            (HEAD_HIRES, 2.0 * np.column_stack([cols[pick], rows[pick]]) + 0.5)):
        pixels, kept = project_points(points, model.K, view.base_from_camera, (model.width, model.height))
        assert np.array_equal(kept, np.arange(len(points)))
        assert np.max(np.abs(pixels - expected)) < 0.05 * model.width / 640


def test_points_behind_or_beside_the_camera_are_dropped(scene: Scene) -> None:
    camera = scene.first.base_from_camera
    model: CameraModel = HEAD_HIRES
    in_camera = np.array([[0.0, 0.0, 1.0],        # on the axis
                          [0.0, 0.0, -1.0],       # behind
                          [0.0, 0.0, 0.0],        # at the centre of projection
                          [0.7, 0.0, 1.0],        # right of the image (half width is 0.61 at 1 m)
                          [0.0, -0.6, 1.0],       # above it
                          [-0.6, 0.45, 1.0]])     # just inside, bottom left
    pixels, kept = project_points(camera.apply(in_camera), model.K, camera, (model.width, model.height))
    assert kept.tolist() == [0, 5]
    assert np.allclose(pixels[0], [model.cx, model.cy])


# -- patches ---------------------------------------------------------------------------------

def test_a_window_on_its_grid_is_exactly_the_area_resize_of_the_crop(scene: Scene) -> None:
    """Windows that start at a multiple of their size (inside the image) are cv2.resize INTER_AREA."""
    image = scene.first.hires
    for scale, window in enumerate(PATCH_WINDOWS_PX):
        starts_v, starts_u = np.arange(0, 960 - window + 1, window), np.arange(0, 1280 - window + 1, window)
        tops, lefts = (a.ravel() for a in np.meshgrid(starts_v, starts_u, indexing="ij"))
        pixels = np.column_stack([lefts, tops]) + window // 2
        features = patch_features(image, pixels)
        assert features.shape == (len(pixels), FEATURE_SIZE) and features.dtype == np.float32
        size = PATCH_SIDE_PX ** 2 * 3
        for top, left, feature in zip(tops, lefts, features[:, scale * size:(scale + 1) * size]):
            crop = image[top:top + window, left:left + window]
            expected = cv2.resize(crop, (PATCH_SIDE_PX, PATCH_SIDE_PX), interpolation=cv2.INTER_AREA)
            assert np.array_equal(feature, expected.ravel() * np.float32(1.0 / 255.0)), (window, top, left)


def test_a_window_off_its_grid_snaps_to_the_nearest_grid_window(scene: Scene) -> None:
    """Centred within half a cell: pixels up to window/62 px from a grid window's centre get it."""
    image = scene.first.hires
    size = PATCH_SIDE_PX ** 2 * 3
    for scale, window in enumerate(PATCH_WINDOWS_PX):
        # the grid window nearest the switch, so that a shifted window sees something else
        centre = np.rint((np.array([640.0, 472.0]) - window // 2) / window) * window + window // 2
        reach = int(np.floor(window / (2 * PATCH_SIDE_PX)))
        offsets = np.array([[du, dv] for du in (-reach, 0, reach) for dv in (-reach, 0, reach)], dtype=float)
        patches = patch_features(image, centre + offsets)[:, scale * size:(scale + 1) * size]
        assert np.all(patches == patches[4]), window
        beyond = patch_features(image, centre[None] + [reach + 1, 0])[:, scale * size:(scale + 1) * size]
        assert np.max(np.abs(beyond[0] - patches[4])) > 0.05, window


def test_windows_past_the_border_see_the_image_reflected(scene: Scene) -> None:
    image = scene.first.hires
    pixels = np.array([[0.0, 0.0], [1279.0, 959.0], [3.4, 700.2], [640.0, 958.6], [1277.0, 20.0]])
    for window in PATCH_WINDOWS_PX:
        reflected = cv2.copyMakeBorder(image, window, window, window, window, cv2.BORDER_REFLECT_101)
        assert np.array_equal(patch_features(image, pixels, (window,)),
                              patch_features(reflected, pixels + window, (window,))), window
    features = patch_features(image, pixels)
    assert features.shape == (len(pixels), FEATURE_SIZE) and 0.0 <= features.min() and features.max() <= 1.0


def test_a_uniform_region_gives_a_uniform_patch(scene: Scene) -> None:
    """The bare wall left of the switch is one colour over the smallest window; the switch is not."""
    image = scene.first.hires
    wall, switch = (200, 480), (640, 480)
    window = PATCH_WINDOWS_PX[0]
    colour = image[wall[1], wall[0]]
    assert np.all(image[wall[1] - window // 2:wall[1] + window // 2 + 1,
                        wall[0] - window // 2:wall[0] + window // 2 + 1] == colour)
    features = patch_features(image, np.array([wall, switch], dtype=float))
    finest = features[:, :PATCH_SIDE_PX ** 2 * 3].reshape(2, PATCH_SIDE_PX, PATCH_SIDE_PX, 3)
    assert np.array_equal(finest[0], np.broadcast_to(colour * np.float32(1.0 / 255.0), finest[0].shape))
    assert np.ptp(finest[1]) > 0.2
    gray = patch_features(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY), np.array([wall], dtype=float))
    assert gray.shape == (1, len(PATCH_WINDOWS_PX) * PATCH_SIDE_PX ** 2)
    with pytest.raises(ValueError, match="smaller than"):
        patch_features(image, np.array([wall], dtype=float), windows_px=(8, 16, 32, 64))


def test_candidate_features_keep_what_the_image_sees_in_step(scene: Scene) -> None:
    view = scene.first
    found = candidate_features(view.cloud, scene.reference, view.hires, HEAD_HIRES.K, view.base_from_camera,
                               np.random.default_rng(5), Sampling(count=300))
    assert len(found.points) == len(found.pixels) == len(found.features) == 300
    pixels, _ = project_points(found.points, HEAD_HIRES.K, view.base_from_camera, (1280, 960))
    assert np.array_equal(pixels, found.pixels)
    assert np.array_equal(found.features[:5], patch_features(view.hires, found.pixels[:5]))    # batch-free


def test_3000_candidates_come_back_from_a_full_scan(scene: Scene) -> None:
    """The issue's scan size; the time it takes is `rosco bench learn`'s, not a test's."""
    view = scene.first
    found = candidate_features(view.cloud, scene.reference, view.hires, HEAD_HIRES.K, view.base_from_camera,
                               np.random.default_rng(6))
    assert len(found.points) == 3000 and found.features.shape == (3000, 4 * 31 * 31 * 3)
    assert np.isfinite(found.features).all()


# -- the PCA basis ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def scans(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Features of 1,500 candidates from each view (the thesis' per-scan count)."""
    out = []
    for seed, view in enumerate((scene.first, scene.second)):
        found = candidate_features(view.cloud, scene.reference, view.hires, HEAD_HIRES.K, view.base_from_camera,
                                   np.random.default_rng(10 + seed), Sampling(count=1500))
        out.append(found.features)
    return out[0], out[1]


@pytest.fixture(scope="module")
def basis(scans: tuple[np.ndarray, np.ndarray]) -> FeatureBasis:
    return FeatureBasis.fit(scans[0])


def test_the_basis_reduces_to_at_most_50_components_that_explain_most_of_the_variance(
        scans: tuple[np.ndarray, np.ndarray], basis: FeatureBasis) -> None:
    first, _ = scans
    ratios = basis.explained_variance_ratio
    assert 1 <= basis.n_components <= 50 and basis.components.shape == (basis.n_components, FEATURE_SIZE)
    assert np.all(np.diff(ratios) <= 1e-7) and ratios[-1] > 0 and ratios.sum() <= 1.0 + 1e-6
    assert ratios[0] > 0.15 and ratios.sum() > 0.7             # a wall, a plate, a tag: few modes
    assert basis.n_components == 50 or ratios.sum() >= 0.99
    assert np.allclose(basis.components @ basis.components.T, np.eye(basis.n_components), atol=1e-4)
    scores = basis.project(first)
    assert scores.shape == (1500, basis.n_components)
    assert np.allclose(scores.min(axis=0), -1.0, atol=1e-4) and np.allclose(scores.max(axis=0), 1.0, atol=1e-4)
    # A looser variance target keeps fewer components.
    assert FeatureBasis.fit(first, variance_kept=0.5).n_components < basis.n_components


def test_a_later_scan_is_projected_with_the_first_scans_statistics(scans: tuple[np.ndarray, np.ndarray],
                                                                   basis: FeatureBasis) -> None:
    _, second = scans
    stored = ((second - basis.mean) / basis.std) @ basis.components.T
    expected = 2.0 * (stored - basis.score_low) / (basis.score_high - basis.score_low) - 1.0
    assert np.allclose(basis.project(second), expected, atol=1e-4)
    # The original's quirk, each batch centred on its own mean, would give something else.
    own_mean = ((second - second.mean(axis=0)) / basis.std) @ basis.components.T
    assert not np.allclose(stored, own_mean, atol=0.5)
    # The second view sees the same wall and switch: its scores stay in about the same range.
    assert np.mean(np.abs(basis.project(second)) <= 1.2) > 0.95
    with pytest.raises(ValueError, match="do not match"):
        basis.project(second[:, :-1])


def test_the_basis_round_trips_through_plain_arrays_exactly(scans: tuple[np.ndarray, np.ndarray],
                                                             basis: FeatureBasis) -> None:
    first, second = scans
    arrays = basis.to_arrays()
    assert arrays["version"] == FeatureBasis.VERSION
    # Stored as a database would: each array as .npy bytes, no pickles allowed.
    blobs = {}
    for name, value in arrays.items():
        buffer = io.BytesIO()
        np.save(buffer, np.asarray(value), allow_pickle=False)
        blobs[name] = buffer.getvalue()
    loaded = {name: np.load(io.BytesIO(blob), allow_pickle=False) for name, blob in blobs.items()}
    rebuilt = FeatureBasis.from_arrays(loaded)
    assert np.array_equal(rebuilt.project(second), basis.project(second))
    assert np.array_equal(rebuilt.project(first), basis.project(first))
    assert np.array_equal(FeatureBasis.fit(first).components, basis.components)     # a refit is the same
    with pytest.raises(ValueError, match="version"):
        FeatureBasis.from_arrays({**loaded, "version": FeatureBasis.VERSION + 1})
    with pytest.raises(ValueError, match="inconsistent"):
        FeatureBasis.from_arrays({**loaded, "std": loaded["std"][:-1]})
