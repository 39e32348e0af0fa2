"""The learner on a synthetic light switch: the first scan fits the action's PCA basis and later
ones reuse it, candidates lie around the user's point and project to their pixels, the seed phase
spreads its tries, labels are the verifier's verdicts, a short practice loop learns to pick the
lever, a failed pick moves elsewhere, and a restarted learner decides exactly as the one before.

The scene is honest: a wall at x = 0 of the task frame (x out of the wall, y along it, z up), a
switch plate with a raised lever at the origin, and a 1280x960 camera 0.6 m out on +x looking
back at it; its image is rendered through the same intrinsics the learner projects with. The
light goes off (the head camera's image darkens) iff the robot acted within 1.5 cm of the lever
in y and z."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from learning.active import BOUNDARY, FAILURE, RANDOM, SEED, SUCCESS, ActiveParams
from learning.features import Sampling, patch_features
from learning.learner import PRACTICE_SAMPLING, Answer, CameraView, Learner, Outcome, ScanView, basis_from_store
from learning.store import LearnerStore, LearnerStoreError
from learning.verify import Snapshot
from learning.verify.image_change import mean_intensity_change
from rosco.frames import Transform
from rosco.images import encode_rgb

ACTION = "light_off"
WIDTH, HEIGHT = 1280, 960
K = np.array([[1000.0, 0.0, 640.0], [0.0, 1000.0, 480.0], [0.0, 0.0, 1.0]])
# The optical frame's axes in the task frame, as columns: x right = +y, y down = -z, z forward = -x.
OPTICAL = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
PLATE_HALF = (0.04, 0.06)               # y, z half-sizes of the switch plate (m), centred on the origin
LEVER_HALF = (0.006, 0.01)              # the lever's, 1 cm out of the wall
LEVER_X = 0.01
WORKS_WITHIN_M = 0.015                  # acting this close to the lever's centre in y and z turns the light off
USER_POINT = (0.0, 0.01, -0.005)        # the user's point: on the plate, next to the lever
# Fewer candidates than practice's 3000 (same spread and radius): the file runs in seconds.
SAMPLING = Sampling(count=300, sigma_m=PRACTICE_SAMPLING.sigma_m, radius_m=PRACTICE_SAMPLING.radius_m,
                    voxel_m=PRACTICE_SAMPLING.voxel_m)
# Where the robot's camera stood for each practice scan: (depth, y, z) of the optical centre.
PRACTICE_CAMERAS = ((0.6, 0.0, 0.0), (0.58, 0.03, 0.01), (0.62, -0.02, 0.02), (0.6, 0.01, -0.03),
                    (0.57, -0.03, -0.01), (0.63, 0.02, 0.03), (0.6, 0.0, 0.02), (0.59, -0.01, 0.0))
FRESH_CAMERA = (0.61, 0.015, -0.02)     # an execution's view, from none of the practice poses
PRACTICE_LABELS = 25
TRIES_PER_SCAN = 5


# -- the scene -------------------------------------------------------------------------------

def camera_at(depth: float = 0.6, y: float = 0.0, z: float = 0.0) -> Transform:
    """The optical frame's pose in the task frame: `depth` m out of the wall, looking at it."""
    return Transform(np.array([depth, y, z]), Rotation.from_matrix(OPTICAL))


def project(points: np.ndarray, camera: Transform) -> np.ndarray:
    """Pinhole pixels (u, v) of task-frame points, written out here rather than taken from the learner."""
    p = np.asarray(points, dtype=float).reshape(-1, 3) - camera.translation
    in_camera = p @ camera.rotation.as_matrix()          # R^T p, row by row
    uvw = in_camera @ K.T
    return uvw[:, :2] / uvw[:, 2:]


def works(point: np.ndarray) -> bool:
    """The ground truth: the light goes off iff the robot acts near the lever."""
    return abs(point[1]) <= WORKS_WITHIN_M and abs(point[2]) <= WORKS_WITHIN_M


def wall_cloud() -> np.ndarray:
    """The depth camera's points of the wall within 0.3 m, 2.5 mm apart; the lever's stand out 1 cm."""
    grid = np.arange(-0.3, 0.3 + 1e-9, 0.0025)
    y, z = (a.ravel() for a in np.meshgrid(grid, grid))
    on_lever = (np.abs(y) <= LEVER_HALF[0]) & (np.abs(z) <= LEVER_HALF[1])
    return np.column_stack([np.where(on_lever, LEVER_X, 0.0), y, z])


CLOUD = wall_cloud()


def draw_rectangle(image: np.ndarray, camera: Transform, x: float, half: tuple[float, float],
                   colour: tuple[int, int, int], thickness: int = -1) -> None:
    corners = project(np.array([[x, -half[0], half[1]], [x, half[0], -half[1]]]), camera)
    (u0, v0), (u1, v1) = np.rint(corners).astype(int)
    cv2.rectangle(image, (int(u0), int(v0)), (int(u1), int(v1)), colour, thickness)


def render(camera: Transform, noise_seed: int) -> np.ndarray:
    """The camera's picture: a grey wall, the light plate with its rim, the dark lever, sensor noise."""
    image = np.full((HEIGHT, WIDTH, 3), 118, np.uint8)
    draw_rectangle(image, camera, 0.0, PLATE_HALF, (226, 224, 218))
    draw_rectangle(image, camera, 0.0, PLATE_HALF, (150, 150, 146), 3)
    draw_rectangle(image, camera, LEVER_X, LEVER_HALF, (70, 68, 64))
    return noisy(image, noise_seed)


# Sensor noise (σ 3 grey levels), drawn once: each picture takes its own window of it.
NOISE = np.random.default_rng(0).standard_normal((HEIGHT + 61, WIDTH + 67, 3), dtype=np.float32) * np.float32(3.0)


def noisy(image: np.ndarray, seed: int) -> np.ndarray:
    top, left = (seed * 17) % 61, (seed * 29) % 67
    noise = NOISE[top:top + image.shape[0], left:left + image.shape[1]]
    return np.clip(image + noise, 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class Shot:
    view: CameraView
    head: np.ndarray            # the head camera's picture (640x480), before acting


def shoot(camera: Transform, noise_seed: int, cloud: np.ndarray = CLOUD) -> Shot:
    image = render(camera, noise_seed)
    head = cv2.resize(image, (WIDTH // 2, HEIGHT // 2), interpolation=cv2.INTER_AREA)
    return Shot(CameraView(cloud, image, K, camera, {"hires.jpg": encode_rgb(image), "rgb.jpg": encode_rgb(head)}),
                head)


def after(shot: Shot, light_went_off: bool, noise_seed: int) -> Snapshot:
    """The head camera after acting: darker if the light went off, else the same scene with new noise."""
    if light_went_off:
        return Snapshot(rgb=(shot.head.astype(np.float32) * 0.8).astype(np.uint8))
    return Snapshot(rgb=noisy(shot.head, noise_seed))


def new_store(root: Path) -> LearnerStore:
    store = LearnerStore("default", root=root)
    store.create_action(ACTION, deployment="hall_light", behavior="behaviors/light_switch.yaml",
                        verification="light_switch", seed=USER_POINT)
    return store


def scan(learner: Learner, camera: Transform, noise_seed: int, **kwargs) -> tuple[ScanView, Shot]:
    shot = shoot(camera, noise_seed)
    return learner.add_scan(ACTION, shot.view, Snapshot(rgb=shot.head), sampling=SAMPLING, **kwargs), shot


@pytest.fixture
def fresh(tmp_path: Path) -> Iterator[tuple[LearnerStore, Learner]]:
    store = new_store(tmp_path / "learning")
    yield store, Learner(store)
    store.close()


# -- scans -----------------------------------------------------------------------------------

def test_the_first_scan_fits_and_stores_the_basis_and_a_second_scan_reuses_it(fresh):
    store, learner = fresh
    camera = camera_at(*PRACTICE_CAMERAS[0])
    assert store.pca_basis(ACTION) is None
    first, shot = scan(learner, camera, 1, stamp=100.0)

    basis = store.pca_basis(ACTION)
    assert basis is not None and basis.version == 1 and first.basis_version == 1
    assert store.scan(first.id).basis_version == 1 and store.scan(first.id).has_pixels
    # Every candidate is seen (the camera looks at the whole sampling ball), and the stored rows are
    # the view's: positions, features bit for bit, pixels, the image files as given.
    assert len(first.positions) == SAMPLING.count == store.scan(first.id).candidates
    positions, features = store.candidates(first.id)
    np.testing.assert_allclose(positions, first.positions, atol=1e-6)
    assert features.dtype == first.features.dtype == np.float32
    np.testing.assert_array_equal(features, first.features)
    np.testing.assert_array_equal(store.pixels(first.id), first.pixels)
    assert store.read_image(first.id, "hires.jpg") == shot.view.images["hires.jpg"]
    assert store.read_image(first.id, "rgb.jpg") == shot.view.images["rgb.jpg"]
    # The features are the stored basis applied to the candidates' patches, and the basis was fitted
    # on this scan: its scores span [-1, 1] on it. (A patch is cut at the nearest pixel: a candidate
    # exactly between two, as this tidy geometry makes a few, may round the other way from the
    # float32 pixel kept.)
    fraction = first.pixels % 1.0
    clear = (np.abs(fraction - 0.5) > 1e-3).all(axis=1)
    assert clear.mean() > 0.9
    raw = patch_features(shot.view.image, first.pixels[clear])
    np.testing.assert_allclose(basis_from_store(basis).project(raw), first.features[clear], atol=1e-4)
    np.testing.assert_allclose(first.features.min(axis=0), -1.0, atol=1e-4)
    np.testing.assert_allclose(first.features.max(axis=0), 1.0, atol=1e-4)

    # Candidates are points of the cloud (the wall or the lever's face) within the radius of the
    # user's point, distinct, and each pixel is inside the image where K and the camera put it.
    assert np.all(np.linalg.norm(first.positions - np.array(USER_POINT), axis=1) <= SAMPLING.radius_m + 1e-9)
    assert np.all(np.isclose(first.positions[:, 0], 0.0) | np.isclose(first.positions[:, 0], LEVER_X))
    assert len(np.unique(np.round(first.positions, 6), axis=0)) == len(first.positions)
    assert np.any(np.isclose(first.positions[:, 0], LEVER_X))          # the lever is among them
    u, v = first.pixels[:, 0], first.pixels[:, 1]
    assert np.all((u >= -0.5) & (u < WIDTH - 0.5) & (v >= -0.5) & (v < HEIGHT - 0.5))
    np.testing.assert_allclose(first.pixels, project(first.positions, camera), atol=1e-3)

    second_camera = camera_at(*PRACTICE_CAMERAS[1])
    second, _ = scan(learner, second_camera, 2, stamp=200.0)
    assert second.id != first.id and second.basis_version == 1
    assert store.pca_basis(ACTION).version == 1                         # still the one basis
    with pytest.raises(LearnerStoreError, match="no PCA basis version 2"):
        store.pca_basis(ACTION, 2)
    assert [(s.id, s.basis_version, s.feature_dim) for s in store.scans(ACTION)] == [
        (first.id, 1, basis.components.shape[0]), (second.id, 1, basis.components.shape[0])]
    np.testing.assert_array_equal(store.candidates(second.id)[1], second.features)
    np.testing.assert_allclose(second.pixels, project(second.positions, second_camera), atol=1e-3)
    # Both scans' tries may still be reported.
    assert learner.view(first.id) is first and learner.view(second.id) is second


@pytest.mark.parametrize("camera", [
    Transform(np.array([0.6, 0.0, 0.0]), Rotation.from_matrix(OPTICAL) * Rotation.from_euler("y", np.pi)),
    camera_at(0.6, 1.5, 0.0),
], ids=["looking away from the wall", "a metre and a half along it"])
def test_a_scan_whose_cloud_the_camera_does_not_see_is_refused_naming_the_action(fresh, camera):
    store, learner = fresh
    shot = shoot(camera, 3)
    with pytest.raises(LearnerStoreError, match=rf"action '{ACTION}'.*camera's view"):
        learner.add_scan(ACTION, shot.view, Snapshot(rgb=shot.head), sampling=SAMPLING)
    assert store.scans(ACTION) == [] and store.pca_basis(ACTION) is None


# -- queries and labels ----------------------------------------------------------------------

def test_the_seed_phase_tries_nearest_the_users_point_then_away_from_a_success(fresh):
    store, learner = fresh
    params = ActiveParams()
    view, shot = scan(learner, camera_at(*PRACTICE_CAMERAS[0]), 4)
    from_seed = np.linalg.norm(view.positions - np.array(USER_POINT), axis=1)

    first = learner.query(view)
    assert first == Answer(view.id, int(np.argmin(from_seed)), SEED, 0.0, -1, seed_phase=True)
    assert works(view.positions[first.index])          # the user pointed next to the lever
    outcome = learner.report(view, first.index, after(shot, True, 5), "seed", "succeeded", stamp=1.0)
    assert (outcome.label, outcome.successes, outcome.failures, outcome.trained) == (1, 1, 0, False)
    assert store.classifier(ACTION) is None

    # Only successes so far: the next try is the candidate nearest the user's point among those
    # seed_spread_m away from the success (a failure is needed, and it is not next to a success).
    second = learner.query(view)
    success = view.positions[first.index]
    away = np.linalg.norm(view.positions - success, axis=1) >= params.seed_spread_m
    assert second.seed_phase and second.reason == SEED
    assert np.linalg.norm(view.positions[second.index] - success) >= params.seed_spread_m
    assert second.index == int(np.argmin(np.where(away, from_seed, np.inf)))
    assert not works(view.positions[second.index])
    outcome = learner.report(view, second.index, after(shot, False, 6), "seed", "succeeded", stamp=2.0)
    assert (outcome.label, outcome.successes, outcome.failures, outcome.trained) == (2, 1, 1, True)

    # Both outcomes: the classifier's boundary query, away from both tries.
    third = learner.query(view)
    assert not third.seed_phase and third.reason == BOUNDARY and third.in_margin > 0
    tried = np.array([view.positions[first.index], view.positions[second.index]])
    assert np.linalg.norm(tried - view.positions[third.index], axis=1).min() >= params.tried_distance_m
    assert third.decision == pytest.approx(
        float(learner.classifier(ACTION, 1).decision(view.features[[third.index]])[0]))


def test_report_labels_with_the_verifiers_verdict_numbers_them_and_records_classifier_and_history(fresh):
    store, learner = fresh
    view, shot = scan(learner, camera_at(*PRACTICE_CAMERAS[0]), 7)
    before = view.before.rgb
    truth = np.array([works(p) for p in view.positions])
    candidates = [learner.query(view).index]
    darker = after(shot, True, 8)
    lit = after(shot, False, 9)
    assert mean_intensity_change(before, darker.rgb) >= 0.016 > mean_intensity_change(before, lit.rgb)

    outcomes: list[Outcome] = [learner.report(view, candidates[0], darker, "practice", "succeeded", stamp=10.0)]
    assert store.classifier(ACTION) is None and not outcomes[0].trained and outcomes[0].in_margin == -1
    # The verdict on the pictures, not where the robot acted, makes the label: a candidate on the
    # lever whose picture did not change is a failure, one off it whose picture darkened a success.
    on, off = np.flatnonzero(truth), np.flatnonzero(~truth)
    for candidate, picture, stamp in ((on[-1], lit, 11.0), (off[0], lit, 12.0), (off[-1], darker, 13.0)):
        candidates.append(int(candidate))
        outcomes.append(learner.report(view, candidates[-1], picture, "practice", "succeeded", stamp=stamp))

    assert [o.label for o in outcomes] == [1, 2, 3, 4]
    assert [o.verdict.success for o in outcomes] == [True, False, False, True]
    assert [(o.successes, o.failures, o.trained) for o in outcomes] == [
        (1, 0, False), (1, 1, True), (1, 2, True), (2, 2, True)]
    labels = store.labels(ACTION)
    assert [(l.n, l.scan, l.candidate, l.label, l.source) for l in labels] == [
        (n, view.id, c, SUCCESS if o.verdict.success else FAILURE, "practice")
        for n, (c, o) in enumerate(zip(candidates, outcomes), start=1)]
    for label, candidate, outcome in zip(labels, candidates, outcomes):
        np.testing.assert_allclose(label.point, view.positions[candidate], atol=1e-9)
        assert label.reading["verification"] == "light_switch"
        assert label.reading["child_outcome"] == "succeeded"
        assert label.reading["reading"] == pytest.approx(outcome.verdict.reading)
    assert labels[0].reading["reading"] == pytest.approx(mean_intensity_change(before, darker.rgb))

    # A classifier record from the second label on (both classes), with the scale-rule gamma and
    # the default C: none is tuned yet.
    records = store.classifiers(ACTION)
    gamma = learner.scale_gamma(ACTION, 1)
    assert [(r.version, r.trained_on_labels, r.basis_version) for r in records] == [(1, 2, 1), (2, 3, 1), (3, 4, 1)]
    assert all(r.hyperparameters == {"gamma": gamma, "C": ActiveParams().cost} for r in records)
    history = store.history(ACTION)
    assert [(h.labels, h.stamp, h.detail) for h in history] == [
        (n, stamp, {"label": n, "success": o.verdict.success, "source": "practice"})
        for n, (o, stamp) in enumerate(zip(outcomes, (10.0, 11.0, 12.0, 13.0)), start=1)]
    assert [h.margin for h in history] == [None] + [o.in_margin for o in outcomes[1:]]
    assert all(o.in_margin >= 0 for o in outcomes[1:])

    # A candidate the scan does not have is refused, and nothing is stored.
    with pytest.raises(LearnerStoreError, match=rf"scan {view.id} has {len(view.positions)} candidates"):
        learner.report(view, len(view.positions), darker, "practice", "succeeded")
    assert store.label_count(ACTION) == 4 and len(store.history(ACTION)) == 4


def test_gamma_is_the_scale_rule_on_the_first_scan_until_a_tuned_record_exists(fresh, tmp_path):
    store, learner = fresh
    first, _ = scan(learner, camera_at(*PRACTICE_CAMERAS[0]), 10)
    second, shot = scan(learner, camera_at(*PRACTICE_CAMERAS[2]), 11)
    stored = store.candidates(first.id)[1].astype(np.float64)
    expected = 1.0 / (stored.shape[1] * stored.var())
    assert learner.scale_gamma(ACTION, 1) == pytest.approx(expected, rel=1e-12)
    later = store.candidates(second.id)[1].astype(np.float64)
    assert 1.0 / (later.shape[1] * later.var()) != pytest.approx(expected, rel=1e-6)   # the first scan's, not any
    # A learner that never saw the scans computes it from the store alone.
    with LearnerStore("default", root=tmp_path / "learning") as again:
        assert Learner(again).scale_gamma(ACTION, 1) == pytest.approx(expected, rel=1e-12)

    assert not learner.classifier(ACTION, 1).trained
    learner.report(second, learner.query(second).index, after(shot, True, 12), "practice", "succeeded")
    learner.report(second, learner.query(second).index, after(shot, False, 13), "practice", "succeeded")
    trained = learner.classifier(ACTION, 1)
    assert (trained.svm.gamma, trained.svm.C) == (pytest.approx(expected, rel=1e-12), ActiveParams().cost)

    store.record_classifier(ACTION, hyperparameters={"gamma": 0.04, "C": 3.0}, trained_on_labels=2,
                            basis_version=1)
    tuned = learner.classifier(ACTION, 1)
    assert (tuned.svm.gamma, tuned.svm.C) == (0.04, 3.0)
    outcome = learner.report(second, learner.query(second).index, after(shot, False, 14), "practice", "succeeded")
    assert outcome.trained and store.classifier(ACTION).hyperparameters == {"gamma": 0.04, "C": 3.0}


# -- practice, execution, restart ------------------------------------------------------------

@dataclass
class Practice:
    root: Path
    store: LearnerStore
    learner: Learner
    views: list[ScanView] = field(default_factory=list)
    # (the query, its outcome, where the robot acted, whether that works)
    tries: list[tuple[Answer, Outcome, np.ndarray, bool]] = field(default_factory=list)


@pytest.fixture(scope="module")
def practice(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Practice]:
    """A practice loop as the robot runs it: scan from the next pose, query, act, let the verifier
    judge what the head camera saw, report; PRACTICE_LABELS labels in all."""
    root = tmp_path_factory.mktemp("practice")
    store = new_store(root)
    run = Practice(root, store, Learner(store, seed=0))
    n = 0
    for pose, where in enumerate(PRACTICE_CAMERAS, start=1):
        view, shot = scan(run.learner, camera_at(*where), 100 + pose, stamp=1000.0 * pose)
        run.views.append(view)
        for _ in range(TRIES_PER_SCAN):
            answer = run.learner.query(view)
            if answer.index is None or n == PRACTICE_LABELS:
                break
            point = view.positions[answer.index]
            n += 1
            outcome = run.learner.report(view, answer.index, after(shot, works(point), 200 + n), "practice",
                                         "succeeded", stamp=1000.0 * pose + n)
            run.tries.append((answer, outcome, point, works(point)))
        if n == PRACTICE_LABELS:
            break
    yield run
    store.close()


def test_a_practice_loop_labels_every_try_by_what_the_camera_saw(practice):
    tries = practice.tries
    assert len(tries) == PRACTICE_LABELS
    assert [outcome.label for _, outcome, _, _ in tries] == list(range(1, PRACTICE_LABELS + 1))
    assert [outcome.verdict.success for _, outcome, _, _ in tries] == [truth for *_, truth in tries]
    successes = sum(truth for *_, truth in tries)
    assert 3 <= successes <= PRACTICE_LABELS - 3                   # it found the lever, and its edges
    labels = practice.store.labels(ACTION)[:PRACTICE_LABELS]
    assert [l.label for l in labels] == [SUCCESS if truth else FAILURE for *_, truth in tries]
    for label, (_, _, point, _) in zip(labels, tries):
        np.testing.assert_allclose(label.point, point, atol=1e-9)
    # Seed phase until both outcomes are in, then the classifier's boundary queries; a classifier
    # record for every label from then on.
    both = next(k for k, (_, outcome, _, _) in enumerate(tries, start=1) if outcome.trained)
    assert all(answer.seed_phase for answer, *_ in tries[:both])
    assert all(answer.reason == BOUNDARY and not answer.seed_phase for answer, *_ in tries[both:])
    records = [r for r in practice.store.classifiers(ACTION) if r.trained_on_labels <= PRACTICE_LABELS]
    assert [r.trained_on_labels for r in records] == list(range(both, PRACTICE_LABELS + 1))
    history = practice.store.history(ACTION)[:PRACTICE_LABELS]
    assert [h.labels for h in history] == list(range(1, PRACTICE_LABELS + 1))
    assert [h.margin for h in history] == [None if not o.trained else o.in_margin for _, o, _, _ in tries]


def test_after_practice_the_pick_works_and_a_failed_pick_moves_elsewhere(practice):
    learner, params = practice.learner, practice.learner.params
    view, shot = scan(learner, camera_at(*FRESH_CAMERA), 300)
    pick = learner.pick(view, [])
    assert pick.index is not None and not pick.seed_phase and pick.reason.startswith("density mode")
    assert pick.decision > 0
    chosen = view.positions[pick.index]
    assert works(chosen), f"picked {chosen}, {np.abs(chosen[1:]).max() * 100:.1f} cm from the lever"

    # The robot acted there and the light stayed on (a slipped finger): the label is a failure, and
    # the next pick of the same scan is another candidate, away from that point.
    failed = learner.report(view, pick.index, after(shot, False, 301), "execution", "succeeded")
    assert not failed.verdict.success
    assert practice.store.labels(ACTION)[-1].label == FAILURE
    again = learner.pick(view, [failed.label])
    assert again.index is not None and again.index != pick.index
    assert np.linalg.norm(view.positions[again.index] - chosen) >= params.tried_distance_m

    # The retrained SVM already calls a fresh failure negative (it is a support vector at about -1),
    # so retraining alone moves the pick. The named labels' points are skipped whatever the
    # classifier says: name any label, and the pick stays tried_distance_m away from its point,
    # though the points of some of them are where the pick would otherwise go.
    unaware = view.positions[learner.pick(view, []).index]
    mattered = 0
    for label in practice.store.labels(ACTION):
        point = np.array(label.point)
        mattered += bool(np.linalg.norm(unaware - point) < params.tried_distance_m)
        avoiding = learner.pick(view, [label.n])
        if avoiding.index is not None:
            assert np.linalg.norm(view.positions[avoiding.index] - point) >= params.tried_distance_m, label
    assert mattered


def test_a_restarted_learner_decides_exactly_as_before_from_the_store_alone(practice):
    with LearnerStore("default", root=practice.root) as store:
        restarted = Learner(store, seed=1)
        for old in practice.views:
            with pytest.raises(LearnerStoreError, match=rf"scan {old.id} .*'before' snapshot is gone"):
                restarted.view(old.id)
        view, _ = scan(restarted, camera_at(*FRESH_CAMERA), 400)
        assert view.basis_version == 1 and store.pca_basis(ACTION).version == 1   # no refit
        assert restarted.scale_gamma(ACTION, 1) == practice.learner.scale_gamma(ACTION, 1)
        before, after_restart = practice.learner.classifier(ACTION, 1), restarted.classifier(ACTION, 1)
        assert after_restart.trained and (after_restart.successes, after_restart.failures) == (
            before.successes, before.failures)
        for features in (view.features, practice.views[0].features):
            np.testing.assert_allclose(after_restart.decision(features), before.decision(features),
                                       rtol=0, atol=1e-12)
        assert restarted.pick(view, []) == practice.learner.pick(view, [])
        assert restarted.query(view) == practice.learner.query(view)


def test_an_action_made_with_random_queries_samples_eligible_candidates_once_it_has_a_classifier(tmp_path):
    """The random-sampling baseline of the experiments: the same seed phase, then no margin rule."""
    store = LearnerStore("default", root=tmp_path / "learning")
    store.create_action(ACTION, deployment="hall_light", behavior="behaviors/light_switch.yaml",
                        verification="light_switch", seed=USER_POINT, query="random")
    learner = Learner(store, seed=0)
    view, shot = scan(learner, camera_at(), 1)
    answers = []
    for n in range(12):
        answer = learner.query(view)
        answers.append(answer)
        learner.report(view, answer.index, after(shot, works(view.positions[answer.index]), 10 + n), "practice",
                       "succeeded")
    reasons = [a.reason for a in answers]
    trained = reasons.index(RANDOM)
    assert trained >= 2 and all(a.seed_phase for a in answers[:trained]), reasons
    assert set(reasons[trained:]) == {RANDOM}, reasons
    picked = view.positions[[a.index for a in answers[trained:]]]
    assert np.ptp(np.linalg.norm(picked - np.asarray(USER_POINT), axis=1)) > 0.03   # anywhere, not one place
    store.close()


def test_a_baseline_try_acts_nearest_the_users_point_and_is_judged_without_a_label(practice):
    view = practice.views[-1]
    labels = practice.store.label_count(ACTION)
    answer = practice.learner.at_user_point(view)
    distances = np.linalg.norm(view.positions - np.asarray(USER_POINT), axis=1)
    assert answer.index == int(np.argmin(distances)) and "baseline" in answer.reason
    shot = shoot(camera_at(*PRACTICE_CAMERAS[len(practice.views) - 1]), 900)
    point = view.positions[answer.index]
    verdict = practice.learner.judge(view, answer.index, after(shot, works(point), 901))
    assert verdict.success == works(point)
    assert practice.store.label_count(ACTION) == labels
