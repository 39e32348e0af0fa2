"""What the learner knows of an action, for people: a summary, the success region drawn over a
scan (as the thesis' Figures 32 and 38), an export of its labels and history, and a re-tuning.

Everything is read from the store the learner process writes; nothing here talks to it. The
classifier is rebuilt as the learner rebuilds it (never unpickled): the latest classifier
record's gamma and C, trained on that record's labels in that record's PCA basis.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, NamedTuple, Sequence

import cv2
import numpy as np
from scipy.spatial import cKDTree

from learning.active import DEFAULT_COSTS, DEFAULT_GAMMAS, SUCCESS, ActiveParams, Classifier, Tuning, train, tune
from learning.store import ClassifierRecord, Label, LearnerStore, LearnerStoreError, Scan
from rosco.errors import UserError
from rosco.files import write_file_atomically
from rosco.images import decode_rgb

HIRES_IMAGE = "hires.jpg"        # the scan's 1280x960 head camera image; store.pixels are in it
NEAREST_LABEL_M = 0.02           # a label of another scan is drawn at this scan's candidate within this
CLASSIFIER_KIND = "rbf_svm"      # the only kind the learner records

# Colours are RGB: the overlay is drawn on the decoded RGB image.
REGION_GREEN, REGION_ALPHA = (40, 200, 60), 0.45
NEGATIVE_RED, NEGATIVE_ALPHA = (230, 40, 40), 0.5
CANDIDATE_BLUE, CANDIDATE_ALPHA = (40, 110, 255), 0.6
SUCCESS_FILL, SUCCESS_OUTLINE = (60, 225, 60), (15, 45, 15)
FAILURE_RED = (235, 20, 20)
LEGEND_PAPER, LEGEND_INK, LEGEND_ALPHA = (255, 255, 255), (20, 20, 20), 0.8


class NoClassifierError(LearnerStoreError):
    """The action has no classifier to rebuild yet (no record, or its labels lack a class)."""


@dataclass(frozen=True)
class PoseSummary:
    order: int
    pose: tuple[float, float, float]    # x, y (m), yaw (rad) on the map
    visits: int
    finished: str | None                # why practice from it stopped; None: not yet


@dataclass(frozen=True)
class ActionSummary:
    """An action at a glance: its labels, its classifier and how far practice has got."""

    home: str
    action: str
    deployment: str
    behavior: str
    verification: str
    verification_params: dict[str, Any]
    complement: str | None
    labels: int
    successes: int
    failures: int
    scans: int
    classifier_version: int | None
    hyperparameters: dict[str, Any] | None
    trained_on_labels: int | None
    stop_reason: str | None             # why learning stopped; None: it goes on (or never started)
    margin: int | None                  # candidates inside the margin, as the last history entry counted
    practice_poses: tuple[PoseSummary, ...]
    query: str = "active"               # how practice picks its tries (store.QUERIES)

    def to_json(self) -> dict[str, Any]:
        """Plain values for json.dumps (tuples become lists)."""
        return asdict(self)


class Tuned(NamedTuple):
    """A grid search's result and the classifier record it became."""

    tuning: Tuning
    record: ClassifierRecord


def summarize(store: LearnerStore, action: str) -> ActionSummary:
    """What `rosco learn status` shows and summary.json holds, read from the store alone."""
    found = store.action(action)
    labels = store.labels(action)
    successes = sum(label.label == SUCCESS for label in labels)
    record = store.classifier(action)
    last = store.history(action, limit=1)    # store.stopped's entry, and its margin count
    return ActionSummary(
        store.home, action, found.deployment, found.behavior, found.verification, found.verification_params,
        found.complement, len(labels), successes, len(labels) - successes, len(store.scans(action)),
        None if record is None else record.version, None if record is None else record.hyperparameters,
        None if record is None else record.trained_on_labels, last[0].stop_reason if last else None,
        last[0].margin if last else None,
        tuple(PoseSummary(p.order, p.pose, p.visits, p.finished) for p in store.practice_poses(action)), found.query)


def rebuild_classifier(store: LearnerStore, action: str) -> Classifier:
    """The action's latest classifier, refitted on the labels and in the basis its record names."""
    return _rebuild(store, action)[0]


def _rebuild(store: LearnerStore, action: str) -> tuple[Classifier, ClassifierRecord]:
    record = store.classifier(action)
    if record is None:
        raise NoClassifierError(f"action '{action}' in home '{store.home}' has no classifier yet "
                                f"({store.label_count(action)} labels): practise first: "
                                f"`rosco learn practice {action}`")
    if record.kind != CLASSIFIER_KIND:
        raise LearnerStoreError(f"action '{action}' in home '{store.home}': classifier v{record.version} is a "
                                f"'{record.kind}', which this ROSCo cannot rebuild (only '{CLASSIFIER_KIND}'): "
                                f"update ROSCo, or re-tune it: `rosco learn tune {action}`")
    data = store.dataset(action, up_to=record.trained_on_labels, basis_version=record.basis_version)
    params = ActiveParams(gamma=float(record.hyperparameters["gamma"]), cost=float(record.hyperparameters["C"]))
    classifier = train(data.features, data.labels, params)
    if not classifier.trained:
        raise NoClassifierError(f"action '{action}' in home '{store.home}': classifier v{record.version} cannot be "
                                f"rebuilt from its {len(data.labels)} labels in basis {record.basis_version}: it "
                                f"{classifier.reason}: practise more: `rosco learn practice {action}`")
    return classifier, record


def can_draw(scan: Scan) -> bool:
    """The scan has what an overlay needs: its candidates' pixels and the image they are in."""
    return scan.has_pixels and HIRES_IMAGE in scan.images


def overlay_scan(store: LearnerStore, action: str, scan_id: int | None = None) -> Scan:
    """The scan to draw: `scan_id`, or the action's latest with candidate pixels and a hires.jpg."""
    scans = store.scans(action)
    drawable = [s for s in scans if can_draw(s)]
    if scan_id is None:
        if not drawable:
            raise LearnerStoreError(f"action '{action}' in home '{store.home}' has no scan with candidate pixels "
                                    f"and a {HIRES_IMAGE} yet ({len(scans)} scans): practise first: "
                                    f"`rosco learn practice {action}`")
        return drawable[-1]
    chosen = next((s for s in scans if s.id == scan_id), None)
    if chosen is None or chosen not in drawable:
        what = "is not one of its scans" if chosen is None else f"lacks candidate pixels or a {HIRES_IMAGE}"
        usable = ", ".join(str(s.id) for s in drawable) or "none yet"
        raise LearnerStoreError(f"action '{action}' in home '{store.home}': scan {scan_id} {what}; "
                                f"scans that can be drawn: {usable}")
    return chosen


def overlay(store: LearnerStore, action: str, scan_id: int | None = None) -> np.ndarray:
    """The predicted success region over the scan's hires.jpg (RGB uint8, the image's size).

    Predicted successes are translucent green discs, predicted failures faint red dots; labeled
    successes are green circles, failures red crosses. A label of another scan is drawn at this
    scan's candidate nearest its point if that is within 2 cm (the points are in the task frame),
    else left out and counted in the legend. Without a classifier (or with one in another PCA
    basis than the scan's features) the candidates are drawn as faint blue dots.
    """
    scan = overlay_scan(store, action, scan_id)
    try:
        image = decode_rgb(store.read_image(scan.id, HIRES_IMAGE))
    except ValueError:
        raise LearnerStoreError(f"action '{action}' in home '{store.home}': scan {scan.id}'s {HIRES_IMAGE} "
                                f"({store.image_path(scan.id, HIRES_IMAGE)}) is not a readable image: "
                                f"draw another scan (`rosco learn show {action} --scan N`)") from None
    pixels = store.pixels(scan.id)
    positions, features = store.candidates(scan.id)
    positive, about = _prediction(store, action, scan, features)
    scale = image.shape[1] / 1280.0
    out = image.copy()
    lines: list[tuple[str | None, str]] = [(None, f"{action}, scan {scan.id} ({len(pixels)} candidates)"),
                                           *((None, text) for text in about)]
    if positive is None:
        _blend_discs(out, pixels, max(1, round(2 * scale)), CANDIDATE_BLUE, CANDIDATE_ALPHA)
        lines.append(("candidate", f"candidates: {len(pixels)}"))
    else:
        _blend_discs(out, pixels[~positive], max(1, round(2 * scale)), NEGATIVE_RED, NEGATIVE_ALPHA)
        _blend_discs(out, pixels[positive], max(2, round(6 * scale)), REGION_GREEN, REGION_ALPHA)
        lines += [("region", f"predicted success: {int(positive.sum())}"),
                  ("negative", f"predicted failure: {int((~positive).sum())}")]
    drawn, left_out = _place_labels(store.labels(action), scan, positions, pixels)
    _draw_labels(out, drawn, scale)
    successes = sum(label.label == SUCCESS for label, _ in drawn)
    lines += [("success", f"success: {successes}"), ("failure", f"failure: {len(drawn) - successes}")]
    others = sum(label.scan != scan.id for label, _ in drawn)
    if others or left_out:
        lines.append((None, f"from other scans: {others} drawn, {left_out} farther than "
                            f"{NEAREST_LABEL_M * 100:g} cm left out"))
    _draw_legend(out, lines, scale)
    return out


def _prediction(store: LearnerStore, action: str, scan: Scan,
                features: np.ndarray) -> tuple[np.ndarray | None, list[str]]:
    """Which of the scan's candidates the classifier predicts to succeed (None: no classifier, or
    one whose features are in another PCA basis than the scan's), and what the legend says of it."""
    try:
        classifier, record = _rebuild(store, action)
    except NoClassifierError:
        return None, ["no classifier yet"]
    about = [f"classifier v{record.version}: gamma {record.hyperparameters['gamma']:.3g}, "
             f"C {record.hyperparameters['C']:.3g}, {record.trained_on_labels} labels"]
    if record.basis_version != scan.basis_version:
        return None, about + [f"its basis is {record.basis_version}, the scan's {scan.basis_version}: no prediction"]
    return classifier.decision(features) > 0, about


def _blend_discs(image: np.ndarray, pixels: np.ndarray, radius: int, colour: tuple[int, int, int],
                 alpha: float) -> None:
    """Blends the union of discs around `pixels` into `image` in place: one dilation of a point
    mask instead of thousands of circles, and overlapping discs do not darken each other."""
    height, width = image.shape[:2]
    uv = np.rint(pixels).astype(np.int64)
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < width) & (uv[:, 1] >= 0) & (uv[:, 1] < height)
    if not inside.any():
        return
    mask = np.zeros((height, width), np.uint8)
    mask[uv[inside, 1], uv[inside, 0]] = 255
    mask = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1)))
    covered = mask.astype(bool)
    image[covered] = np.rint(image[covered] * (1.0 - alpha) + np.asarray(colour) * alpha).astype(np.uint8)


def _place_labels(labels: list[Label], scan: Scan, positions: np.ndarray,
                  pixels: np.ndarray) -> tuple[list[tuple[Label, np.ndarray]], int]:
    """Each label with the pixel it is drawn at, and how many of other scans have no candidate near."""
    own = [(label, pixels[label.candidate]) for label in labels if label.scan == scan.id]
    others = [label for label in labels if label.scan != scan.id]
    if not others or not len(positions):
        return own, len(others)
    distance, nearest = cKDTree(positions).query(np.array([label.point for label in others]),
                                                 distance_upper_bound=NEAREST_LABEL_M)
    near = [(label, pixels[i]) for label, d, i in zip(others, distance, nearest) if np.isfinite(d)]
    return own + near, len(others) - len(near)


def _draw_labels(image: np.ndarray, placed: list[tuple[Label, np.ndarray]], scale: float) -> None:
    radius, size, thickness = max(3, round(8 * scale)), max(6, round(18 * scale)), max(2, round(3 * scale))
    for label, (u, v) in sorted(placed, key=lambda item: item[0].label):    # successes on top
        centre = (int(round(u)), int(round(v)))
        if label.label == SUCCESS:
            cv2.circle(image, centre, radius, SUCCESS_FILL, -1, cv2.LINE_AA)
            cv2.circle(image, centre, radius, SUCCESS_OUTLINE, max(1, thickness - 1), cv2.LINE_AA)
        else:
            cv2.drawMarker(image, centre, FAILURE_RED, cv2.MARKER_TILTED_CROSS, size, thickness, cv2.LINE_AA)


def _draw_legend(image: np.ndarray, lines: list[tuple[str | None, str]], scale: float) -> None:
    """A box in the top-left corner: one line per entry, each after its symbol's swatch."""
    font, font_scale, ink = cv2.FONT_HERSHEY_SIMPLEX, max(0.4, 0.55 * scale), 1
    (_, text_h), baseline = cv2.getTextSize("Ag", font, font_scale, ink)
    step, pad, swatch = text_h + baseline + 6, max(6, round(10 * scale)), text_h + 6
    width = max(cv2.getTextSize(text, font, font_scale, ink)[0][0] for _, text in lines) + swatch + 3 * pad
    height = step * len(lines) + pad
    x0 = y0 = pad
    x1, y1 = min(image.shape[1], x0 + width), min(image.shape[0], y0 + height)
    box = image[y0:y1, x0:x1]
    box[:] = np.rint(box * (1.0 - LEGEND_ALPHA) + np.asarray(LEGEND_PAPER) * LEGEND_ALPHA).astype(np.uint8)
    for i, (symbol, text) in enumerate(lines):
        baseline_y = y0 + pad // 2 + (i + 1) * step - baseline - 3
        centre = (x0 + pad + swatch // 2, baseline_y - text_h // 2)
        if symbol == "region":
            cv2.circle(image, centre, swatch // 2, REGION_GREEN, -1, cv2.LINE_AA)
        elif symbol == "negative":
            cv2.circle(image, centre, 2, NEGATIVE_RED, -1, cv2.LINE_AA)
        elif symbol == "candidate":
            cv2.circle(image, centre, 2, CANDIDATE_BLUE, -1, cv2.LINE_AA)
        elif symbol == "success":
            cv2.circle(image, centre, swatch // 2 - 1, SUCCESS_FILL, -1, cv2.LINE_AA)
            cv2.circle(image, centre, swatch // 2 - 1, SUCCESS_OUTLINE, 1, cv2.LINE_AA)
        elif symbol == "failure":
            cv2.drawMarker(image, centre, FAILURE_RED, cv2.MARKER_TILTED_CROSS, swatch - 2, 2, cv2.LINE_AA)
        x = x0 + pad if symbol is None else x0 + 2 * pad + swatch
        cv2.putText(image, text, (x, baseline_y), font, font_scale, LEGEND_INK, ink, cv2.LINE_AA)


def png_bytes(rgb: np.ndarray) -> bytes:
    """A PNG file of an RGB image (lossless: the overlay's thin marks stay sharp)."""
    ok, data = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("cannot encode the image as PNG")
    return data.tobytes()


def write_output(path: Path, data: bytes) -> None:
    """Writes a file the user asked for atomically; a failure is a one-line error naming it."""
    try:
        write_file_atomically(path, data)
    except OSError as err:
        raise UserError(f"cannot write {path}: {err.strerror or err}: pick another place") from None


def export(store: LearnerStore, action: str, out_dir: Path) -> list[Path]:
    """labels.csv, history.csv, summary.json and (if a scan can be drawn) overlay.png in `out_dir`."""
    out_dir = Path(out_dir)
    labels = io.StringIO()
    table = csv.writer(labels, lineterminator="\n")
    table.writerow(["n", "scan", "candidate", "x", "y", "z", "label", "source", "stamp", "reading"])
    for label in store.labels(action):
        table.writerow([label.n, label.scan, label.candidate, *label.point, label.label, label.source, label.stamp,
                        json.dumps(label.reading, sort_keys=True)])
    history = io.StringIO()
    table = csv.writer(history, lineterminator="\n")
    table.writerow(["stamp", "labels", "margin", "stop_reason", "detail"])
    for entry in store.history(action):
        table.writerow([entry.stamp, entry.labels, "" if entry.margin is None else entry.margin,
                        entry.stop_reason or "", json.dumps(entry.detail, sort_keys=True)])
    files = {"labels.csv": labels.getvalue().encode(), "history.csv": history.getvalue().encode(),
             "summary.json": (json.dumps(summarize(store, action).to_json(), indent=2) + "\n").encode()}
    if any(can_draw(s) for s in store.scans(action)):
        files["overlay.png"] = png_bytes(overlay(store, action))
    written = []
    for name, data in files.items():
        write_output(out_dir / name, data)
        written.append(out_dir / name)
    return written


def tune_action(store: LearnerStore, action: str, gammas: Sequence[float] = DEFAULT_GAMMAS,
                costs: Sequence[float] = DEFAULT_COSTS) -> Tuned:
    """Grid-searches gamma and C on every label in the action's latest basis and records the
    best as its next classifier, which the learner then uses from its next retrain."""
    basis = store.pca_basis(action)
    if basis is None:
        raise LearnerStoreError(f"action '{action}' in home '{store.home}' has no PCA basis yet (no reduced "
                                f"features to tune on): practise first: `rosco learn practice {action}`")
    count = store.label_count(action)
    data = store.dataset(action, up_to=count, basis_version=basis.version)
    try:
        tuning = tune(data.features, data.labels, tuple(gammas), tuple(costs))
    except ValueError as err:
        raise LearnerStoreError(f"action '{action}' in home '{store.home}' cannot be tuned on its labels in basis "
                                f"{basis.version}: {err}: practise more: `rosco learn practice {action}`") from None
    record = store.record_classifier(action, hyperparameters={"gamma": tuning.gamma, "C": tuning.cost},
                                     trained_on_labels=count, kind=CLASSIFIER_KIND, basis_version=basis.version)
    return Tuned(tuning, record)
