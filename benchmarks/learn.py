"""`rosco bench learn`: one behavior pair learned from scratch and tried from seeded start poses,
against the no-learning baseline on the same poses: `rosco experiment learn` reduced (one pair,
a small label budget, no random-sampling twin). The per-step costs are measured afterwards on the
scans and labels the run stored.
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from experiments.learn import Experiment, Settings
from experiments.learn_report import summarize
from learning.active import ActiveParams, train
from learning.features import patch_features
from learning.learner import Learner
from learning.store import LearnerStore
from rosco.images import decode_rgb

PAIR = "living_light"
LABELS = 12
DEFAULT_TRIALS = 3
SEED = 14


def _costs(store: LearnerStore, action: str) -> dict[str, float]:
    """feature, retrain and classification costs on the action's stored scans and labels."""
    scan = [s for s in store.scans(action) if s.has_pixels][-1]
    image = decode_rgb(store.read_image(scan.id, "hires.jpg"))
    pixels = store.pixels(scan.id)
    started = time.perf_counter()
    patch_features(image, pixels)
    feature_ms = (time.perf_counter() - started) * 1e3 / len(pixels)
    data = store.dataset(action, basis_version=scan.basis_version)
    gamma = Learner(store).scale_gamma(action, scan.basis_version)
    started = time.perf_counter()
    classifier = train(data.features, data.labels, ActiveParams(gamma=gamma))
    retrain_ms = (time.perf_counter() - started) * 1e3
    _, features = store.candidates(scan.id)
    started = time.perf_counter()
    if classifier.trained:
        classifier.decision(features)
    classify_ms = (time.perf_counter() - started) * 1e3
    return {"feature_ms_per_candidate": round(feature_ms, 4), "retrain_ms": round(retrain_ms, 2),
            "classify_scan_ms": round(classify_ms, 1), "scan_candidates": int(len(features))}


def run(n: int | None = None, quiet: bool = False) -> dict:
    settings = Settings([PAIR], trials=n or DEFAULT_TRIALS, budget=LABELS, seed=SEED,
                        arms=("learned", "no_learning"), random_baseline=False)
    say = (lambda text: None) if quiet else (lambda text: print(text, file=sys.stderr, flush=True))
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="rosco-bench-learn-") as folder:
        experiment = Experiment(settings, Path(folder), say=say)
        summary = summarize(experiment.run())
        first = experiment.pairs[0].first.action
        with LearnerStore("default", root=experiment.home / "learning") as store:
            costs = _costs(store, first)
    examples = [a["examples"] for a in summary["actions"].values() if a["converged"]]
    return {"benchmark": "learn", "pair": PAIR, "label_budget": LABELS, "trials_per_action": settings.trials,
            "seed": SEED, "examples_to_converge": statistics.median(examples) if examples else None,
            "examples": {a: f["examples"] for a, f in summary["actions"].items()},
            "stop_reasons": {a: f["stop_reason"] for a, f in summary["actions"].items()},
            "first_try_success": summary["first_try_success"], "within_2_tries": summary["within_2_tries"],
            "baseline_first_try_success": summary["baseline_first_try_success"],
            "wall_s_per_pair": round(time.monotonic() - started, 1), **costs}
