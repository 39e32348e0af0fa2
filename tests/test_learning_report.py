"""The learner's report: the overlay paints green where the switch was learned to work and
nowhere else, labels of other scans land at the nearest candidate (task frame) or are left out,
export writes files that parse back to the store's rows, tune records a classifier from its grid,
and `rosco learn` prints, draws and names an unknown action with its home and the known ones."""
from __future__ import annotations

import csv
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np
import pytest

from learning.active import FAILURE, SUCCESS
from learning.features import FeatureBasis, patch_features
from learning.report import NoClassifierError, export, overlay, rebuild_classifier, summarize, tune_action
from learning.store import LearnerStore, LearnerStoreError, PcaBasis
from rosco.cli import main
from rosco.files import is_temporary
from rosco.images import decode_rgb, encode_rgb

SWITCH = dict(deployment="living_light", behavior="behaviors/light_switch.yaml", verification="light_changed",
              seed=(0.8, 0.0, 0.0), complement="light_off", verification_params={"threshold": 0.016})
WIDTH, HEIGHT = 640, 480
TOGGLE = (396, 264, 444, 336)            # the switch's toggle in the image: u0, v0, u1, v1 (px)
GRID_U, GRID_V = np.arange(300, 541, 12), np.arange(180, 421, 12)
MM_PER_PX = 1.0                          # the wall is 1 mm per pixel: the grid is 12 mm apart


def scene(shift: tuple[int, int] = (0, 0)) -> np.ndarray:
    """A switch plate with a dark toggle on a grey wall, with a little sensor noise; `shift` moves
    the camera's view of it (another base pose)."""
    du, dv = shift
    image = np.full((HEIGHT, WIDTH, 3), 118, np.uint8)
    cv2.rectangle(image, (340 + du, 200 + dv), (500 + du, 400 + dv), (226, 224, 218), -1)
    cv2.rectangle(image, (340 + du, 200 + dv), (500 + du, 400 + dv), (150, 150, 146), 2)
    u0, v0, u1, v1 = TOGGLE
    cv2.rectangle(image, (u0 + du, v0 + dv), (u1 + du, v1 + dv), (70, 68, 64), -1)
    noise = np.random.default_rng(1).normal(0, 3, image.shape)
    return np.clip(image + noise, 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class Device:
    hires: bytes                 # hires.jpg as the learner stores it
    rgb: np.ndarray              # what it decodes to
    pixels: np.ndarray           # (n, 2) u, v
    positions: np.ndarray        # (n, 3) task frame, m
    features: np.ndarray         # (n, k), PCA-reduced
    basis: FeatureBasis
    truth: np.ndarray            # (n,) the candidate is on the toggle: acting there succeeds


def grid_pixels() -> np.ndarray:
    u, v = np.meshgrid(GRID_U, GRID_V)
    return np.column_stack([u.ravel(), v.ravel()]).astype(np.float32)


def task_points(pixels: np.ndarray, shift: tuple[int, int] = (0, 0)) -> np.ndarray:
    """Where on the wall (task frame, m) each pixel of a view shifted by `shift` looks."""
    u, v = pixels[:, 0] - shift[0], pixels[:, 1] - shift[1]
    return np.column_stack([np.full(len(u), 0.8), (420 - u) * MM_PER_PX / 1000, (300 - v) * MM_PER_PX / 1000])


def on_toggle(pixels: np.ndarray) -> np.ndarray:
    u0, v0, u1, v1 = TOGGLE
    return (pixels[:, 0] >= u0) & (pixels[:, 0] <= u1) & (pixels[:, 1] >= v0) & (pixels[:, 1] <= v1)


@pytest.fixture(scope="module")
def device() -> Device:
    hires = encode_rgb(scene(), quality=90)
    rgb = decode_rgb(hires)
    pixels = grid_pixels()
    raw = patch_features(rgb, pixels)
    basis = FeatureBasis.fit(raw)
    return Device(hires, rgb, pixels, task_points(pixels), basis.project(raw), basis, on_toggle(pixels))


def store_basis(basis: FeatureBasis) -> PcaBasis:
    return PcaBasis(basis.mean, basis.std, basis.components, basis.score_low, basis.score_high)


def add_device_scan(store: LearnerStore, device: Device, version: int, **where) -> int:
    small = cv2.resize(device.rgb, (320, 240), interpolation=cv2.INTER_AREA)
    return store.add_scan("light_on", device.positions, device.features, pixels=device.pixels,
                          images={"hires.jpg": device.hires, "rgb.jpg": encode_rgb(small)},
                          basis_version=version, **where).id


def training_labels(device: Device) -> list[tuple[int, int]]:
    """(candidate, label): 20 of the 35 toggle candidates, 15 failures just around the toggle and 25 elsewhere."""
    rng = np.random.default_rng(7)
    u0, v0, u1, v1 = TOGGLE
    u, v = device.pixels[:, 0], device.pixels[:, 1]
    around = ~device.truth & (u >= u0 - 30) & (u <= u1 + 30) & (v >= v0 - 30) & (v <= v1 + 30)
    far = ~device.truth & ~around
    picks = [(int(i), SUCCESS) for i in rng.choice(np.flatnonzero(device.truth), 20, replace=False)]
    picks += [(int(i), FAILURE) for i in rng.choice(np.flatnonzero(around), 15, replace=False)]
    picks += [(int(i), FAILURE) for i in rng.choice(np.flatnonzero(far), 25, replace=False)]
    return [picks[i] for i in rng.permutation(len(picks))]


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory, device: Device) -> Path:
    """A store root whose home 'default' has practised light_on from two poses: 60 labels, a
    classifier and a history, built once (120 transactions) and copied into each test."""
    root = tmp_path_factory.mktemp("learned")
    build_learned(root, device).close()
    return root


def learned_store(learned: Path, root: Path) -> LearnerStore:
    shutil.copytree(learned, root, dirs_exist_ok=True)
    return LearnerStore("default", root=root)


def build_learned(root: Path, device: Device) -> LearnerStore:
    store = LearnerStore("default", root=root)
    store.create_action("light_on", **SWITCH)
    version = store.save_pca_basis("light_on", store_basis(device.basis)).version
    store.add_practice_pose("light_on", (1.2, -0.4, np.pi / 2))
    store.add_practice_pose("light_on", (1.0, 0.3, 1.2))
    scan = add_device_scan(store, device, version, practice_pose=1, base_pose=(1.2, -0.4, np.pi / 2))
    for k, (candidate, label) in enumerate(training_labels(device), start=1):
        store.add_label("light_on", scan, candidate, label, "practice", stamp=1000.0 + k,
                        reading={"verification": "light_changed", "reading": {"change": 0.05 if label > 0 else 0.001}})
        store.record_history("light_on", margin=max(0, 30 - k), stamp=1000.5 + k, detail={"label": k})
    store.finish_practice_pose("light_on", 1, "converged")
    # tune's choice on this scene. The default gamma 0.5 recognises only the labeled points
    # themselves: 50 scores in [-1, 1] lie some 14 (squared) apart, and exp(-0.5 * 14) is 0.001.
    store.record_classifier("light_on", hyperparameters={"gamma": 0.1, "C": 1.0},
                            trained_on_labels=store.label_count("light_on"), basis_version=version)
    store.record_history("light_on", margin=0, stop_reason="converged: no candidate inside the margin", stamp=2000.0)
    return store


def greenish(image: np.ndarray) -> np.ndarray:
    rgb = image.astype(int)
    return rgb[..., 1] - np.maximum(rgb[..., 0], rgb[..., 2]) > 30


def strong_red(image: np.ndarray, u: float, v: float, half: int = 4) -> int:
    """Pixels of a failure's cross (saturated red) in the window around (u, v)."""
    u, v = int(round(u)), int(round(v))
    rgb = image[v - half:v + half + 1, u - half:u + half + 1].astype(int)
    return int(((rgb[..., 0] > 190) & (rgb[..., 1] < 80) & (rgb[..., 2] < 80)).sum())


def success_mark(image: np.ndarray, u: float, v: float) -> bool:
    """A success's filled circle: saturated green at its centre."""
    r, g, b = image[int(round(v)), int(round(u))].astype(int)
    return g > 190 and r < 110 and b < 110


# -- the overlay -----------------------------------------------------------------------------

def test_the_overlay_paints_the_predicted_region_green_on_the_toggle_and_not_elsewhere(tmp_path, device, learned):
    store = learned_store(learned, tmp_path)
    image = overlay(store, "light_on")
    assert image.shape == device.rgb.shape and image.dtype == np.uint8
    assert not greenish(device.rgb).any()
    labeled = {candidate for candidate, _ in training_labels(device)}
    unlabeled = np.array([i not in labeled for i in range(len(device.pixels))])
    u, v = np.rint(device.pixels).astype(int).T
    painted = greenish(image)[v, u]
    # The toggle's candidates nobody tried are predicted there too; the wall and the plate are not.
    assert painted[device.truth & unlabeled].mean() >= 0.8
    u0, v0, u1, v1 = TOGGLE
    away = (u < u0 - 24) | (u > u1 + 24) | (v < v0 - 24) | (v > v1 + 24)
    assert painted[away].mean() <= 0.03
    # Over the whole candidate area (the legend is above it), green lies on and next to the toggle.
    area = greenish(image)[GRID_V[0] - 12:GRID_V[-1] + 13, GRID_U[0] - 12:GRID_U[-1] + 13]
    rows, cols = np.nonzero(area)
    rows, cols = rows + GRID_V[0] - 12, cols + GRID_U[0] - 12
    near = (cols >= u0 - 14) & (cols <= u1 + 14) & (rows >= v0 - 14) & (rows <= v1 + 14)
    assert len(rows) > 500 and near.mean() >= 0.9
    # The labels are drawn: a circle at each success, a cross at each failure.
    for candidate, label in training_labels(device):
        pu, pv = device.pixels[candidate]
        if label == SUCCESS:
            assert success_mark(image, pu, pv)
        else:
            assert strong_red(image, pu, pv) >= 4
    # A scan in a newer basis than the classifier's gets no prediction rather than a wrong one;
    # the labels, taken at the same points, are drawn on it.
    newer = store.save_pca_basis("light_on", store_basis(device.basis)).version
    add_device_scan(store, device, newer)
    image = overlay(store, "light_on")
    assert not greenish(image)[v, u][device.truth & unlabeled].any()
    assert all(success_mark(image, *device.pixels[c]) for c, label in training_labels(device) if label == SUCCESS)


def test_labels_of_another_scan_are_drawn_at_its_nearest_candidate_within_2_cm_else_left_out(tmp_path, device):
    store = LearnerStore("default", root=tmp_path)
    store.create_action("light_on", **SWITCH)
    version = store.save_pca_basis("light_on", store_basis(device.basis)).version
    first = add_device_scan(store, device, version)
    # The second view is taken from elsewhere: the wall is 40 px left and 20 px lower in its image,
    # and it sees only the candidates from u = 360 to 480 of the first view's grid.
    shift = (-40, 20)
    hires = encode_rgb(scene(shift), quality=90)
    seen = (device.pixels[:, 0] >= 360) & (device.pixels[:, 0] <= 480)
    pixels = device.pixels[seen] + np.array(shift, np.float32)
    second = store.add_scan("light_on", task_points(pixels, shift), device.features[seen], pixels=pixels,
                            images={"hires.jpg": hires}, basis_version=version).id

    def first_view(u: int, v: int) -> int:
        return int(np.flatnonzero((device.pixels[:, 0] == u) & (device.pixels[:, 1] == v))[0])

    store.add_label("light_on", first, first_view(420, 300), SUCCESS, "practice")   # seen by both: 0 cm
    store.add_label("light_on", first, first_view(348, 300), FAILURE, "practice")   # 12 mm from u = 360
    store.add_label("light_on", first, first_view(324, 396), FAILURE, "practice")   # 36 mm: left out
    store.add_label("light_on", second, 0, FAILURE, "practice")                     # its own candidate 0
    image = overlay(store, "light_on")
    assert image.shape == (HEIGHT, WIDTH, 3)
    sx, sy = shift
    assert success_mark(image, 420 + sx, 300 + sy)                 # where the second view sees the point
    assert not success_mark(image, 420, 300)                       # not where the first view saw it
    assert strong_red(image, 360 + sx, 300 + sy) >= 4              # at the nearest candidate, 12 mm on
    assert strong_red(image, 348 + sx, 300 + sy) == 0
    assert strong_red(image, 324 + sx, 396 + sy, half=8) == 0      # the one 36 mm off is not drawn
    assert strong_red(image, 360 + sx, 396 + sy, half=8) == 0
    u, v = pixels[0]
    assert strong_red(image, u, v) >= 4                            # the second scan's own label
    # No classifier yet: the candidates are drawn, but no region: below the legend, the only green
    # is the success's circle.
    rows, cols = np.nonzero(greenish(image))
    below = rows > 150
    assert below.any() and (np.hypot(cols[below] - (420 + sx), rows[below] - (300 + sy)) <= 6).all()
    # The first view, drawn on request, shows its own labels where it saw them.
    again = overlay(store, "light_on", scan_id=first)
    assert success_mark(again, 420, 300) and strong_red(again, 348, 300) >= 4 and strong_red(again, 324, 396) >= 4


def test_the_overlay_and_the_rebuild_say_what_is_missing_and_what_to_do(tmp_path, device):
    store = LearnerStore("default", root=tmp_path)
    store.create_action("light_on", **SWITCH)
    with pytest.raises(LearnerStoreError, match=r"'light_on' in home 'default' has no scan with candidate pixels "
                                                r"and a hires.jpg yet \(0 scans\): practise first"):
        overlay(store, "light_on")
    version = store.save_pca_basis("light_on", store_basis(device.basis)).version
    scan = add_device_scan(store, device, version)
    bare = store.add_scan("light_on", device.positions, device.features, basis_version=version).id
    with pytest.raises(LearnerStoreError, match=rf"scan {bare} lacks candidate pixels or a hires.jpg; "
                                                rf"scans that can be drawn: {scan}"):
        overlay(store, "light_on", scan_id=bare)
    with pytest.raises(LearnerStoreError, match=rf"scan 99 is not one of its scans; scans that can be drawn: {scan}"):
        overlay(store, "light_on", scan_id=99)
    with pytest.raises(NoClassifierError, match=r"'light_on' in home 'default' has no classifier yet \(0 labels\): "
                                                r"practise first: `rosco learn practice light_on`"):
        rebuild_classifier(store, "light_on")
    store.add_label("light_on", scan, 0, FAILURE, "seed")
    store.record_classifier("light_on", hyperparameters={"gamma": 0.5, "C": 10}, trained_on_labels=1,
                            basis_version=version)
    with pytest.raises(NoClassifierError, match=r"v1 cannot be rebuilt from its 1 labels in basis 1: it needs a "
                                                r"success .*practise more: `rosco learn practice light_on`"):
        rebuild_classifier(store, "light_on")
    assert overlay(store, "light_on").shape == (HEIGHT, WIDTH, 3)   # drawn without a region
    with pytest.raises(LearnerStoreError, match=r"'light_on' in home 'default' cannot be tuned .*at least 2 "
                                                r"successes and 2 failures, got 0 and 1"):
        tune_action(store, "light_on")


# -- summary, export, tune -------------------------------------------------------------------

def test_the_summary_counts_labels_scans_poses_and_names_the_classifier_and_the_stop(tmp_path, learned):
    summary = summarize(learned_store(learned, tmp_path), "light_on")
    assert (summary.home, summary.labels, summary.successes, summary.failures, summary.scans) == (
        "default", 60, 20, 40, 1)
    assert (summary.classifier_version, summary.hyperparameters, summary.trained_on_labels) == (
        1, {"gamma": 0.1, "C": 1.0}, 60)
    assert summary.stop_reason == "converged: no candidate inside the margin" and summary.margin == 0
    assert (summary.verification, summary.complement) == ("light_changed", "light_off")
    assert [(p.order, p.visits, p.finished) for p in summary.practice_poses] == [(1, 1, "converged"), (2, 0, None)]
    assert json.loads(json.dumps(summary.to_json()))["practice_poses"][0]["pose"] == [1.2, -0.4, np.pi / 2]


def test_export_writes_files_that_parse_back_to_the_stores_rows(tmp_path, learned):
    store = learned_store(learned, tmp_path / "store")
    out = tmp_path / "exports" / "light_on"
    written = export(store, "light_on", out)
    assert sorted(p.name for p in written) == ["history.csv", "labels.csv", "overlay.png", "summary.json"]
    assert sorted(out.iterdir()) == sorted(written)                  # no temporary file left
    assert not any(is_temporary(p) for p in out.iterdir())
    with open(out / "labels.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    labels = store.labels("light_on")
    assert len(rows) == len(labels) == 60
    assert [int(r["n"]) for r in rows] == list(range(1, 61))
    assert [int(r["label"]) for r in rows] == [label.label for label in labels]
    assert [json.loads(r["reading"]) for r in rows] == [label.reading for label in labels]
    assert [tuple(float(r[k]) for k in "xyz") for r in rows] == [label.point for label in labels]
    assert {(int(r["scan"]), r["source"]) for r in rows} == {(labels[0].scan, "practice")}
    with open(out / "history.csv", newline="") as file:
        history = list(csv.DictReader(file))
    assert len(history) == len(store.history("light_on")) == 61
    assert history[0]["margin"] == "29" and history[-1]["stop_reason"].startswith("converged")
    assert json.loads(history[3]["detail"]) == {"label": 4}
    summary = json.loads((out / "summary.json").read_text())
    assert summary == summarize(store, "light_on").to_json() | {"practice_poses": summary["practice_poses"]}
    assert (summary["labels"], summary["successes"], summary["classifier_version"]) == (60, 20, 1)
    png = cv2.cvtColor(cv2.imread(str(out / "overlay.png")), cv2.COLOR_BGR2RGB)
    assert np.array_equal(png, overlay(store, "light_on"))         # lossless
    # An action with no scan to draw gets the tables but no overlay.
    store.create_action("light_off", **{**SWITCH, "complement": "light_on"})
    assert [p.name for p in export(store, "light_off", tmp_path / "off")] == [
        "labels.csv", "history.csv", "summary.json"]
    assert (tmp_path / "off" / "labels.csv").read_text().count("\n") == 1


def test_tune_records_the_best_of_its_grid_and_the_rebuild_then_uses_it(tmp_path, learned):
    store = learned_store(learned, tmp_path)
    gammas, costs = (0.003, 0.1, 3.0), (0.1, 10.0)
    tuning, record = tune_action(store, "light_on", gammas, costs)
    assert tuning.gamma in gammas and tuning.cost in costs
    assert tuning.score >= 0.9                                      # the toggle is learnable from its look
    assert record == store.classifier("light_on") and record.version == 2
    assert record.hyperparameters == {"gamma": tuning.gamma, "C": tuning.cost}
    assert (record.trained_on_labels, record.basis_version) == (60, store.pca_basis("light_on").version)
    rebuilt = rebuild_classifier(store, "light_on")
    assert (rebuilt.svm.gamma, rebuilt.svm.C) == (tuning.gamma, tuning.cost)
    assert (rebuilt.successes, rebuilt.failures) == (20, 40)


# -- rosco learn -----------------------------------------------------------------------------

@pytest.fixture
def home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, learned: Path) -> Iterator[LearnerStore]:
    """$ROSCO_HOME is tmp_path: the store `rosco learn` opens is $ROSCO_HOME/learning/default."""
    monkeypatch.setenv("ROSCO_HOME", str(tmp_path))
    with learned_store(learned, tmp_path / "learning") as store:
        yield store


def test_rosco_learn_status_prints_a_table_and_one_action_in_detail(home, capsys):
    home.create_action("light_off", **{**SWITCH, "complement": "light_on"})
    assert main(["learn", "status"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:6] == ["ACTION", "DEPLOYMENT", "LABELS", "+", "-", "SCANS"]
    assert lines[1].split()[:6] == ["light_off", "living_light", "0", "0", "0", "0"]
    assert lines[1].endswith("no labels yet")
    assert lines[2].split()[:9] == ["light_on", "living_light", "60", "20", "40", "1", "v1", "(gamma", "0.1,"]
    assert "1/2 done" in lines[2] and lines[2].endswith("stopped: converged: no candidate inside the margin")
    assert main(["learn", "status", "light_on"]) == 0
    detail = capsys.readouterr().out
    assert "  verification:  light_changed {\"threshold\": 0.016}\n" in detail
    assert "  labels:        60: 20 successes, 40 failures, on 1 scan\n" in detail
    assert "  classifier:    v1 (gamma 0.1, C 1), trained on 60 labels\n" in detail
    assert "finished: converged" in detail and "not finished" in detail
    assert main(["learn", "status", "light_on", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["successes"] == 20
    assert main(["learn", "status", "--json"]) == 0
    assert [s["action"] for s in json.loads(capsys.readouterr().out)] == ["light_off", "light_on"]


def test_rosco_learn_names_an_unknown_action_or_home_and_what_to_do(home, capsys, tmp_path):
    for command in (["status", "ligth_on"], ["show", "ligth_on", "-o", str(tmp_path / "o.png")],
                    ["tune", "ligth_on"], ["export", "ligth_on", "-o", str(tmp_path / "x")]):
        assert main(["learn", *command]) == 2
        assert capsys.readouterr().err.strip() == (
            "rosco learn: error: no learning action 'ligth_on' in home 'default': did you mean 'light_on'? "
            "known: light_on (or pass --home)")
    assert not (tmp_path / "o.png").exists() and not (tmp_path / "x").exists()
    assert main(["learn", "status", "--home", "kitchen"]) == 2
    err = capsys.readouterr().err
    assert "home 'kitchen' has no learner store" in err and "homes with one: default: pass --home NAME" in err
    assert not (tmp_path / "learning" / "kitchen").exists()       # a mistyped home leaves no database
    assert main(["learn", "show", "light_on", "-o", str(tmp_path / "o.png"), "--scan", "7"]) == 2
    assert "'light_on' in home 'default': scan 7 is not one of its scans" in capsys.readouterr().err


def test_rosco_learn_show_and_export_write_their_files(home, capsys, tmp_path):
    out = tmp_path / "pictures" / "overlay.png"
    assert main(["learn", "show", "light_on", "-o", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}: action 'light_on', scan 1\n"
    png = cv2.cvtColor(cv2.imread(str(out)), cv2.COLOR_BGR2RGB)
    assert np.array_equal(png, overlay(home, "light_on"))
    assert main(["learn", "export", "light_on", "-o", str(tmp_path / "export")]) == 0
    assert sorted(p.name for p in (tmp_path / "export").iterdir()) == [
        "history.csv", "labels.csv", "overlay.png", "summary.json"]
    assert main(["learn", "show", "light_on", "-o", str(tmp_path / "o.jpg")]) == 2
    assert "writes PNG" in capsys.readouterr().err


def test_rosco_learn_tune_records_the_classifier_the_learner_uses_next(home, capsys):
    assert main(["learn", "tune", "light_on", "--gammas", "0.003,0.1", "--costs", "1"]) == 0
    record = home.classifier("light_on")
    assert record.version == 2 and record.hyperparameters["gamma"] in (0.003, 0.1)
    lines = capsys.readouterr().out.splitlines()
    gamma = record.hyperparameters["gamma"]
    assert lines[0].startswith(f"tuned 'light_on' on 60 labels (basis 1): gamma {gamma:.3g}, C 1, balanced accuracy")
    assert lines[1] == "recorded as classifier v2: the learner uses it from its next retrain"
    with pytest.raises(SystemExit):
        main(["learn", "tune", "light_on", "--gammas", "0.1,-1"])
    assert "'0.1,-1' is not a list of numbers above 0" in capsys.readouterr().err
