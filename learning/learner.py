"""The learner's decisions, on the store: scans to candidates, queries, picks, labels, retraining.

No LCM here: the process (learning.service) feeds it what the robot sensed and sends what it
decided. Every fact is in the SQLite store as it is decided (one transaction each); what is
kept in memory is rebuilt from the store (the PCA basis, the classifier) or only needed until
the try ends (a scan's candidates and its "before" snapshot).

Candidates are kept in the deployment's task frame, which hangs from the device's tag: labels
from different views and visits then describe the same places on the device.
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from learning.active import (FAILURE, SEED, SUCCESS, ActiveParams, Classifier, Query, best_point, next_query,
                             train)
from learning.features import FeatureBasis, Sampling, patch_features, project_points, sample_candidates
from learning.store import LearnerStore, LearnerStoreError, PcaBasis
from learning.verify import Snapshot, Verdict, verifier
from rosco.frames import Transform

# Candidate spreads in the task frame (x out of the surface: any depth; y along it; z up). The
# original's practice spread was (1.0, 0.1, 0.04) m in its base frame; a wall switch plate is
# 7-8 cm wide and 11-13 cm tall, so y and z get 6 cm here.
PRACTICE_SAMPLING = Sampling(count=3000, sigma_m=(1.0, 0.06, 0.06), radius_m=0.25)
KEPT_SCANS = 8          # scans whose try may still be reported


@dataclass(frozen=True)
class CameraView:
    """What one scan saw: the cloud and the high-resolution image, placed in the task frame."""

    cloud: np.ndarray               # n x 3, task frame
    image: np.ndarray               # H x W x 3 uint8, the 1280x960 camera
    K: np.ndarray                   # its intrinsics
    camera: Transform               # its optical frame in the task frame
    images: Mapping[str, bytes]     # encoded files to keep with the scan ("hires.jpg", "rgb.jpg")


@dataclass(frozen=True)
class ScanView:
    """A stored scan with what its try needs until it is reported."""

    id: int
    action: str
    positions: np.ndarray           # k x 3, task frame
    pixels: np.ndarray              # k x 2 in the image
    features: np.ndarray            # k x d, in the action's basis
    basis_version: int
    before: Snapshot


@dataclass(frozen=True)
class Answer:
    """Where to act (a candidate of a scan), or why nowhere."""

    scan: int
    index: int | None
    reason: str
    decision: float = 0.0
    in_margin: int = -1
    seed_phase: bool = False


@dataclass(frozen=True)
class Outcome:
    """A judged try: the verdict and the label it became."""

    verdict: Verdict
    label: int                      # the label's number
    successes: int
    failures: int
    trained: bool
    in_margin: int


def basis_for_store(basis: FeatureBasis) -> PcaBasis:
    return PcaBasis(basis.mean, basis.std, basis.components, basis.score_low, basis.score_high)


def basis_from_store(stored: PcaBasis) -> FeatureBasis:
    k = len(stored.components)
    return FeatureBasis(stored.mean, stored.scale, stored.components, stored.low, stored.high, np.full(k, np.nan))


class Learner:
    """The decisions of every action of one home's store; safe to call from several threads."""

    def __init__(self, store: LearnerStore, params: ActiveParams = ActiveParams(), seed: int = 0) -> None:
        self.store, self.params = store, params
        self._rng = np.random.default_rng(seed)
        self._lock = threading.RLock()
        self._bases: dict[str, tuple[int, FeatureBasis]] = {}
        self._views: OrderedDict[int, ScanView] = OrderedDict()
        self._classifiers: dict[str, tuple[tuple[Any, ...], Classifier]] = {}
        self._gammas: dict[tuple[str, int], float] = {}

    # -- scans -------------------------------------------------------------------------------
    def add_scan(self, action: str, view: CameraView, before: Snapshot, sampling: Sampling = PRACTICE_SAMPLING,
                 practice_pose: int | None = None, base_pose: tuple[float, float, float] | None = None,
                 stamp: float | None = None) -> ScanView:
        """Candidates around the user's point, described and stored; the action's first scan also
        fits its PCA basis."""
        seed = np.asarray(self.store.action(action).seed, dtype=float)
        with self._lock:
            points = sample_candidates(view.cloud, seed, self._rng, sampling)
        height, width = view.image.shape[:2]
        pixels, seen = project_points(points, view.K, view.camera, (width, height))
        if not len(seen):
            raise LearnerStoreError(f"action '{action}': no point of the cloud within {sampling.radius_m:g} m of the "
                                    f"user's point is in the camera's view: is the robot in front of the device?")
        raw = patch_features(view.image, pixels)
        version, basis = self._basis(action, raw)
        features = basis.project(raw)
        scan = self.store.add_scan(action, points[seen], features, images=dict(view.images), stamp=stamp,
                                   practice_pose=practice_pose, base_pose=base_pose, basis_version=version,
                                   pixels=pixels)
        stored = ScanView(scan.id, action, points[seen], pixels.astype(np.float32), features, version, before)
        with self._lock:
            self._views[scan.id] = stored
            while len(self._views) > KEPT_SCANS:
                self._views.popitem(last=False)
        return stored

    def view(self, scan_id: int) -> ScanView:
        with self._lock:
            found = self._views.get(scan_id)
        if found is None:
            raise LearnerStoreError(f"scan {scan_id} is not the learner's any more (it restarted, or it is older than "
                                    f"its last {KEPT_SCANS} scans): its 'before' snapshot is gone; try again")
        return found

    def _basis(self, action: str, raw: np.ndarray) -> tuple[int, FeatureBasis]:
        with self._lock:
            if action not in self._bases:
                stored = self.store.pca_basis(action)
                if stored is None:
                    stored = self.store.save_pca_basis(action, basis_for_store(FeatureBasis.fit(raw)))
                self._bases[action] = (stored.version, basis_from_store(stored))
            return self._bases[action]

    # -- deciding ----------------------------------------------------------------------------
    def classifier(self, action: str, basis_version: int) -> Classifier:
        """Trained on every label of the action in this basis, with its latest hyperparameters
        (`rosco learn tune` records new ones); rebuilt only when either changed."""
        labels = self.store.label_count(action)
        record = self.store.classifier(action)
        hyper = dict(record.hyperparameters) if record is not None else {}
        params = replace(self.params, gamma=float(hyper.get("gamma", self.scale_gamma(action, basis_version))),
                         cost=float(hyper.get("C", self.params.cost)))
        key = (labels, basis_version, params.gamma, params.cost)
        with self._lock:
            cached = self._classifiers.get(action)
            if cached is not None and cached[0] == key:
                return cached[1]
        data = self.store.dataset(action, basis_version=basis_version)
        fitted = train(data.features, data.labels, params)
        with self._lock:
            self._classifiers[action] = (key, fitted)
        return fitted

    def scale_gamma(self, action: str, basis_version: int) -> float:
        """The RBF width before `rosco learn tune` chose one: 1 / (k · variance) of the basis'
        first scan (scikit-learn's "scale" rule). The original's 0.5 suits a few dimensions: on 50
        scores in [-1, 1] two candidates lie ~14 apart (squared), the kernel between them is
        ~0.001, and the SVM predicts success only at the labeled points themselves."""
        key = (action, basis_version)
        with self._lock:
            if key in self._gammas:
                return self._gammas[key]
        first = next(s for s in self.store.scans(action) if s.basis_version == basis_version)
        features = self.store.candidates(first.id)[1].astype(np.float64)
        gamma = 1.0 / (features.shape[1] * max(float(features.var()), 1e-6))
        with self._lock:
            self._gammas[key] = gamma
        return gamma

    def tried(self, action: str) -> np.ndarray:
        return self.store.dataset(action).positions

    def query(self, view: ScanView) -> Answer:
        """Train: the action's query on this scan (the seed phase's until there is a classifier):
        the margin rule, or a random eligible candidate for the random-sampling baseline."""
        classifier = self.classifier(view.action, view.basis_version)
        action = self.store.action(view.action)
        with self._lock:
            found: Query = next_query(classifier, view.features, view.positions, np.asarray(action.seed, dtype=float),
                                      self.tried(view.action), params=self.params,
                                      rng=self._rng if action.query == "random" else None)
        decision = float(classifier.decision(view.features[[found.index]])[0]) \
            if classifier.trained and found.index is not None else 0.0
        return Answer(view.id, found.index, found.reason, decision, found.in_margin if classifier.trained else -1,
                      seed_phase=found.reason == SEED)

    def pick(self, view: ScanView, failed_labels: list[int]) -> Answer:
        """Execute: the density mode of the predicted successes, away from this execution's
        failures; without a classifier or a predicted success, the untried candidate nearest the
        user's point (the original fell back to seed exploration)."""
        classifier = self.classifier(view.action, view.basis_version)
        failed = np.array([label.point for label in self.store.labels(view.action)
                           if label.n in set(failed_labels)], dtype=float).reshape(-1, 3)
        if classifier.trained:
            decision = classifier.decision(view.features)
            chosen = best_point(view.positions, decision, failed, self.params)
            if chosen.index is not None:
                return Answer(view.id, chosen.index, f"{chosen.reason} ({chosen.positives} predicted successes)",
                              float(decision[chosen.index]))
        seed = np.asarray(self.store.action(view.action).seed, dtype=float)
        untrained = Classifier(classifier.successes, classifier.failures, reason="no predicted success")
        fallback = next_query(untrained, view.features, view.positions, seed, self.tried(view.action),
                              params=replace(self.params, seed_tries=10 ** 6))
        why = "no classifier yet" if not classifier.trained else "no candidate is predicted to succeed"
        return Answer(view.id, fallback.index, f"{why}: the untried point nearest the user's", seed_phase=True)

    def at_user_point(self, view: ScanView) -> Answer:
        """Baseline: the candidate nearest the user's point, whatever was learned (no learning)."""
        seed = np.asarray(self.store.action(view.action).seed, dtype=float)
        nearest = int(np.argmin(np.linalg.norm(view.positions - seed, axis=1)))
        return Answer(view.id, nearest, "the user's point (baseline: no learning)")

    # -- labels ------------------------------------------------------------------------------
    def judge(self, view: ScanView, candidate: int, after: Snapshot) -> Verdict:
        """The verification function's verdict on a try, without a label (a baseline try)."""
        action = self.store.action(view.action)
        if not 0 <= candidate < len(view.positions):
            raise LearnerStoreError(f"scan {view.id} has {len(view.positions)} candidates: {candidate} is not one")
        return verifier(action.verification)(view.before, after, action.verification_params)

    def report(self, view: ScanView, candidate: int, after: Snapshot, source: str, child_outcome: str,
               stamp: float | None = None) -> Outcome:
        """Judges the try, stores the label, retrains and records the classifier."""
        action = self.store.action(view.action)
        verdict = self.judge(view, candidate, after)
        reading = {"verification": action.verification, "reading": verdict.reading, "text": verdict.text,
                   "child_outcome": child_outcome}
        label = self.store.add_label(view.action, view.id, candidate, SUCCESS if verdict.success else FAILURE,
                                     source, reading=reading, stamp=stamp,
                                     point=tuple(float(v) for v in view.positions[candidate]))
        classifier = self.classifier(view.action, view.basis_version)
        in_margin = -1
        if classifier.trained:
            self.store.record_classifier(view.action, hyperparameters={"gamma": classifier.svm.gamma,
                                                                       "C": classifier.svm.C},
                                         trained_on_labels=label.n, basis_version=view.basis_version)
            in_margin = self.query(view).in_margin
        self.store.record_history(view.action, margin=None if in_margin < 0 else in_margin, stamp=stamp,
                                  detail={"label": label.n, "success": verdict.success, "source": source})
        return Outcome(verdict, label.n, classifier.successes, classifier.failures, classifier.trained, in_margin)

    def counts(self, action: str) -> tuple[int, int]:
        """(successes, failures) of every label of the action."""
        labels = self.store.dataset(action).labels
        return int(np.count_nonzero(labels == SUCCESS)), int(np.count_nonzero(labels == FAILURE))
