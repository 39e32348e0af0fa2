"""The learner's classifier, active learning, stop rule and execution pick (thesis §5.2.4, §5.3).

Pure code the learner process calls: feature vectors (PCA-projected, n x d), their candidates'
3D positions (n x 3, metres, all in one frame: the mechanism's) and labels in {-1, +1}. No LCM,
no threads, no files.

- Classifier: an RBF-kernel C-SVC refitted on all labels after every label, with the thesis'
  cost split C- = C, C+ = C * #neg / #pos (successes are rare, so each one weighs more). It is
  not fitted until there is at least one success and one failure; `Classifier.reason` says
  what is missing. `tune` grid-searches gamma and C on a labeled set.
- Active learning (Schohn & Cohn, as the thesis' eq. 4 writes it): label the unlabeled
  candidate closest to the boundary, but only if it is closer than every support vector, i.e.
  |f(x)| < min over support vectors of |f(sv)| (the original compared with the closest
  support vector, not with the unit margin |f| = 1). Before the classifier exists, try the
  candidates nearest the user's point, as the original's seed phase did.
- That rule needs a larger C than the original's 0.5: with a small C nearly every label is a
  bounded support vector inside the margin, the closest one can sit almost on the boundary,
  and no candidate is closer: on the synthetic device of the tests (3 % label noise, 100-label
  budget), C = 0.5 stopped at chance accuracy after 5-11 labels in 1-4 of 5 runs (gamma
  0.05-0.5); C = 10 never did: it stopped after 28-89 labels at 0.87-0.98 balanced accuracy,
  or at the budget (perhaps why the original switched the rule off). Hence the default C = 10;
  gamma stays the original's 0.5; `tune` finds both for real features.
- Stop: the original's margin rule was switched off, so training never stopped by itself.
  `StopRule` stops after K consecutive scans with no candidate inside that margin, when the
  seed phase is spent, or at the label budget, and says which. Below `min_labels`, or while
  the classifier predicts no success on the scan, the margin is not believed (in a run on
  2026-12-20, living_light_off "converged" after 20 labels, 3 of them successes, with no
  candidate of its scan predicted to succeed). Below `min_labels`: in a 2026-12-20 run, living_light_on had no candidate inside its margin on 4
  scans running after 4 labels (2 of each, all support vectors), and "converged" there.
- Execution: the kernel-density mode of the positive-predicted candidates' 3D positions (the
  original used image coordinates); a failure there is excluded from the next pick.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.neighbors import KernelDensity
from sklearn.svm import SVC

SUCCESS, FAILURE = 1, -1

# Query reasons: the first two come with a candidate, the others say why there is none.
SEED = "seed"                  # no classifier yet: the untried candidate nearest the user's point
BOUNDARY = "boundary"          # the candidate closest to the boundary, inside the margin
RANDOM = "random"              # the baseline's query: any eligible candidate, drawn at random
CONVERGED = "converged"        # no eligible candidate is closer to the boundary than the support vectors
SCAN_LIMIT = "scan limit"      # this scan has had its labels_per_scan tries
SEED_SPENT = "seed spent"      # seed_tries tries without both a success and a failure
NONE_ELIGIBLE = "none eligible"  # every candidate is too far from the seed or too near a tried point

# tune's default grid: log-spaced, as the original's wider search (1e-5 ... 1e4) but sized for
# small data sets (99 pairs, ~1 s on 100 labels).
DEFAULT_GAMMAS = tuple(np.logspace(-3, 1, 9))
DEFAULT_COSTS = tuple(np.logspace(-2, 3, 11))


def _param(default: float | int, unit: str, doc: str) -> float | int:
    return field(default=default, metadata={"unit": unit, "doc": doc})


@dataclass(frozen=True)
class ActiveParams:
    """The learner's thresholds, declared once so the block and the CLI can show them."""

    gamma: float = _param(0.5, "1/feature^2", "RBF kernel width exp(-gamma |x - x'|^2); the original's paper value")
    cost: float = _param(10.0, "", "SVM cost C of a failure; a success costs C * #failures / #successes")
    seed_radius_m: float = _param(0.5, "m", "candidates farther than this from the user's point are never tried")
    tried_distance_m: float = _param(0.01, "m", "candidates nearer than this to a tried point are skipped")
    seed_spread_m: float = _param(0.08, "m", "seed phase: the skip distance while every try has succeeded")
    seed_tries: int = _param(30, "labels", "seed phase: give up after this many tries without both outcomes")
    labels_per_scan: int = _param(6, "labels", "tries from one scan before the robot moves to the next pose")
    quiet_scans: int = _param(4, "scans", "stop after this many consecutive scans with no candidate in the margin")
    min_labels: int = _param(20, "labels", "below this many labels the margin rule never says converged: the "
                                           "candidate nearest the boundary is asked anyway")
    label_budget: int = _param(100, "labels", "stop training at this many labels")
    kde_bandwidth_m: float = _param(0.015, "m", "execution: Gaussian kernel width of the positives' density")

    def __post_init__(self) -> None:
        bad = [f.name for f in fields(self) if not getattr(self, f.name) > 0]
        if bad:
            raise ValueError(f"learning parameters must be > 0: {', '.join(bad)}")

    @classmethod
    def describe(cls) -> list[tuple[str, float | int, str, str]]:
        """(name, default, unit, meaning) of every parameter, for help texts."""
        return [(f.name, f.default, f.metadata["unit"], f.metadata["doc"]) for f in fields(cls)]


def class_weights(labels: np.ndarray) -> dict[int, float]:
    """The thesis' cost split: failures 1, successes #failures / #successes."""
    positives = int(np.count_nonzero(labels == SUCCESS))
    return {FAILURE: 1.0, SUCCESS: (len(labels) - positives) / positives}


@dataclass(frozen=True)
class Classifier:
    """The SVM fitted on all labels so far, or why there is none yet (`reason`)."""

    successes: int
    failures: int
    svm: SVC | None = None
    margin: float = 0.0   # min |f| over the support vectors: candidates below it are worth a try
    reason: str = ""

    @property
    def trained(self) -> bool:
        return self.svm is not None

    def decision(self, features: np.ndarray) -> np.ndarray:
        """Signed distances f(x) to the boundary (> 0: success predicted)."""
        if self.svm is None:
            raise RuntimeError(f"no classifier yet: {self.reason}")
        return self.svm.decision_function(features)


def train(features: np.ndarray, labels: np.ndarray, params: ActiveParams = ActiveParams()) -> Classifier:
    """Fit on every label so far (the original retrained after each one; data sets stay < 200)."""
    labels = np.asarray(labels)
    if not np.isin(labels, (FAILURE, SUCCESS)).all():
        raise ValueError(f"labels must be -1 or +1, got {sorted(set(labels.tolist()) - {FAILURE, SUCCESS})}")
    successes = int(np.count_nonzero(labels == SUCCESS))
    failures = len(labels) - successes
    if not successes or not failures:
        missing = "a success and a failure" if not len(labels) else "a success" if not successes else "a failure"
        return Classifier(successes, failures, reason=f"needs {missing} ({successes} successes, {failures} failures)")
    svm = SVC(kernel="rbf", gamma=params.gamma, C=params.cost, class_weight=class_weights(labels))
    svm.fit(features, labels)
    margin = float(np.abs(svm.decision_function(svm.support_vectors_)).min())
    return Classifier(successes, failures, svm, margin)


@dataclass(frozen=True)
class Tuning:
    gamma: float
    cost: float
    score: float   # mean balanced accuracy over the held-out folds


def tune(features: np.ndarray, labels: np.ndarray, gammas: tuple[float, ...] = DEFAULT_GAMMAS,
         costs: tuple[float, ...] = DEFAULT_COSTS, folds: int = 5) -> Tuning:
    """The best (gamma, C) by stratified cross-validation, scored by balanced accuracy.

    Balanced, because successes are the minority; folds shrink to the minority's count so every
    fold holds both classes.
    """
    labels = np.asarray(labels)
    minority = min(np.count_nonzero(labels == SUCCESS), np.count_nonzero(labels == FAILURE))
    if minority < 2:
        raise ValueError(f"tuning needs at least 2 successes and 2 failures, got "
                         f"{np.count_nonzero(labels == SUCCESS)} and {np.count_nonzero(labels == FAILURE)}")
    search = GridSearchCV(SVC(kernel="rbf", class_weight=class_weights(labels)),
                          {"gamma": list(gammas), "C": list(costs)}, scoring="balanced_accuracy",
                          cv=StratifiedKFold(min(folds, minority), shuffle=True, random_state=0))
    search.fit(features, labels)
    return Tuning(float(search.best_params_["gamma"]), float(search.best_params_["C"]), float(search.best_score_))


@dataclass(frozen=True)
class Query:
    """The candidate to try next (index into the scan), or None and why (`reason`)."""

    index: int | None
    reason: str
    in_margin: int = 0     # eligible candidates closer to the boundary than the support vectors
    too_far: int = 0       # candidates beyond seed_radius_m of the user's point
    too_near: int = 0      # candidates within the skip distance of a tried point


def _near(points: np.ndarray, others: np.ndarray, distance: float) -> np.ndarray:
    """Which points lie within `distance` of any of `others`."""
    if not len(others):
        return np.zeros(len(points), dtype=bool)
    squared = ((points[:, None, :] - others[None, :, :]) ** 2).sum(axis=2)
    return squared.min(axis=1) < distance ** 2


def next_query(classifier: Classifier, features: np.ndarray, positions: np.ndarray, seed: np.ndarray,
               tried: np.ndarray, scan_labels: int = 0, params: ActiveParams = ActiveParams(),
               rng: np.random.Generator | None = None) -> Query:
    """Which candidate of this scan to try next.

    With `rng`, the random-sampling baseline: once the classifier exists, an eligible candidate
    drawn uniformly instead of the one nearest the boundary (the seed phase is the same). Its
    in_margin is still counted, but it never says CONVERGED: it runs to its label budget.

    `tried` (m x 3) are the positions labeled so far, `scan_labels` the tries made from this
    scan. With a classifier: the smallest |f| among eligible candidates inside the margin.
    Without: the eligible candidate nearest the seed, skipping seed_spread_m around tried points
    while every try has succeeded (a failure is needed, and it is not next to a success).
    Candidates beyond seed_radius_m are skipped, not labeled negative as the original did: a
    label no try produced would teach the classifier distance, not appearance.
    """
    if scan_labels >= params.labels_per_scan:
        return Query(None, SCAN_LIMIT)
    tried = np.asarray(tried, dtype=float).reshape(-1, 3)
    from_seed = np.linalg.norm(positions - seed, axis=1)
    far = from_seed > params.seed_radius_m
    spread = params.seed_spread_m if not classifier.trained and classifier.failures == 0 else params.tried_distance_m
    near = _near(positions, tried, spread) & ~far
    eligible = ~far & ~near
    counts = {"too_far": int(far.sum()), "too_near": int(near.sum())}
    if not classifier.trained:
        if len(tried) >= params.seed_tries:
            return Query(None, SEED_SPENT, **counts)
        if not eligible.any():
            return Query(None, NONE_ELIGIBLE, **counts)
        return Query(int(np.argmin(np.where(eligible, from_seed, np.inf))), SEED, **counts)
    if not eligible.any():
        return Query(None, NONE_ELIGIBLE, **counts)
    decision = classifier.decision(features)
    distance = np.where(eligible, np.abs(decision), np.inf)
    in_margin = int(np.count_nonzero(distance < classifier.margin))
    if rng is not None:
        return Query(int(rng.choice(np.flatnonzero(eligible))), RANDOM, in_margin, **counts)
    # An empty margin is believed only from min_labels labels on, and only from a classifier
    # that predicts success somewhere on the scan: one that predicts none has learned nothing
    # of the device yet (far from every label f is its intercept, and |b| can exceed the margin).
    if not in_margin and (classifier.successes + classifier.failures < params.min_labels
                          or not np.any(decision[eligible] > 0)):
        return Query(int(np.argmin(distance)), BOUNDARY, 0, **counts)
    if not in_margin:
        return Query(None, CONVERGED, 0, **counts)
    return Query(int(np.argmin(distance)), BOUNDARY, in_margin, **counts)


@dataclass
class StopRule:
    """When training ends: K consecutive scans with nothing to try, the seed phase spent, or the budget.

    Fed once per scan with the scan's first query (the thesis' per-pose test: after driving up,
    is any candidate closer to the boundary than the support vectors?) and the labels so far.
    """

    quiet_scans: int
    label_budget: int
    quiet: int = 0     # consecutive scans so far with nothing to try
    reason: str = ""   # why it stopped; "" while training goes on

    @classmethod
    def of(cls, params: ActiveParams) -> StopRule:
        return cls(params.quiet_scans, params.label_budget)

    @property
    def stopped(self) -> bool:
        return bool(self.reason)

    def budget_left(self, labels: int) -> int:
        """Labels still allowed: the caller caps a scan's tries with it."""
        return max(0, self.label_budget - labels)

    def scan(self, first: Query, labels: int) -> bool:
        """Count one scan; True once training should stop (then `reason` says why)."""
        if self.stopped:
            return True
        self.quiet = self.quiet + 1 if first.reason in (CONVERGED, NONE_ELIGIBLE) else 0
        if labels >= self.label_budget:
            self.reason = f"label budget reached ({labels} of {self.label_budget} labels)"
        elif first.reason == SEED_SPENT:
            self.reason = f"seed phase spent: {labels} tries without both a success and a failure"
        elif self.quiet >= self.quiet_scans and first.reason == CONVERGED:
            self.reason = f"converged: no candidate inside the margin for {self.quiet} consecutive scans"
        elif self.quiet >= self.quiet_scans:
            self.reason = (f"nothing to try for {self.quiet} consecutive scans: every candidate too far "
                           f"from the user's point or too near a tried one")
        return self.stopped


@dataclass(frozen=True)
class Pick:
    """Where to act (index into the scan), or None with the reason."""

    index: int | None
    reason: str
    positives: int = 0   # candidates predicted to succeed (after excluding failed points)


def best_point(positions: np.ndarray, decision_values: np.ndarray, failed: np.ndarray | None = None,
               params: ActiveParams = ActiveParams()) -> Pick:
    """The positive-predicted candidate at the densest place of the positives (their KDE mode).

    The mode is sought among the positive candidates themselves: a scan samples the surface
    far more densely than the bandwidth, and the pick is then one predicted to succeed. The
    density's relative tolerance of 1e-3 halves the time (150 ms for 3,000 positives).
    `failed` are the points that failed during this execution: after a failure the caller adds
    the negative, retrains, re-classifies the same scan and calls this again; the failed
    points are excluded even if the retrained classifier still calls them positive.
    """
    positive = decision_values > 0
    if failed is not None:
        positive &= ~_near(positions, np.asarray(failed, dtype=float).reshape(-1, 3), params.tried_distance_m)
    count = int(positive.sum())
    if not count:
        return Pick(None, "no predicted success: no candidate of this scan is classified positive")
    points = positions[positive]
    kde = KernelDensity(kernel="gaussian", bandwidth=params.kde_bandwidth_m, rtol=1e-3).fit(points)
    density = kde.score_samples(points)
    return Pick(int(np.flatnonzero(positive)[np.argmax(density)]), "density mode of the positives", count)
