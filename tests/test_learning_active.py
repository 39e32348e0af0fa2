"""The learner's classifier, active learning, stop rule and execution pick (learning.active)."""
from __future__ import annotations

import numpy as np
import pytest

from learning.active import (BOUNDARY, CONVERGED, NONE_ELIGIBLE, SEED, SEED_SPENT, ActiveParams, Query, StopRule,
                             best_point, class_weights, next_query, train, tune)

SEED_POINT = np.zeros(3)


class Device:
    """A synthetic switch plate: success inside a wavy disc on the y-z plane (x is depth).

    Features are what a camera would give, not the position itself: 20 random Fourier features
    of the position (a nonlinear embedding with a 3 cm length scale) plus noise; 3 % of the
    outcomes are flipped, as a verification function sometimes errs.
    """

    FEATURES, LENGTH_M, NOISE, FLIPPED = 20, 0.03, 0.05, 0.03

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.frequencies = self.rng.normal(0.0, 1.0 / self.LENGTH_M, (self.FEATURES, 2))
        self.phases = self.rng.uniform(0.0, 2 * np.pi, self.FEATURES)

    @staticmethod
    def succeeds(positions: np.ndarray) -> np.ndarray:
        y, z = positions[:, 1] - 0.01, positions[:, 2]
        return np.hypot(y, z) < 0.05 + 0.012 * np.cos(3 * np.arctan2(z, y))

    def features(self, positions: np.ndarray) -> np.ndarray:
        clean = np.cos(positions[:, 1:] @ self.frequencies.T + self.phases)
        return clean + self.rng.normal(0.0, self.NOISE, clean.shape)

    def scan(self, count: int = 400) -> np.ndarray:
        """Candidates from a Gaussian prior around the user's point (5 cm on the plate)."""
        return np.column_stack([self.rng.normal(0.0, 0.002, count), self.rng.normal(0.0, 0.05, (count, 2))])

    def outcome(self, position: np.ndarray) -> int:
        label = 1 if self.succeeds(position[None])[0] else -1
        return -label if self.rng.random() < self.FLIPPED else label


def held_out_grid() -> np.ndarray:
    side = np.linspace(-0.1, 0.1, 41)
    y, z = (a.ravel() for a in np.meshgrid(side, side))
    grid = np.column_stack([np.zeros_like(y), y, z])
    return grid[np.linalg.norm(grid, axis=1) < 0.1]


def balanced_accuracy(predicted: np.ndarray, truth: np.ndarray) -> float:
    return 0.5 * (np.mean(predicted[truth]) + np.mean(~predicted[~truth]))


def labels_to_reach(seed: int, active: bool, target: float, budget: int) -> int:
    """Labels the training loop needs to reach `target` on the held-out grid (budget + 1: never).

    Both arms run the same seed phase; then the active arm asks next_query at the boundary, the
    random arm asks it for a random eligible candidate (the product's baseline query).
    """
    params = ActiveParams(label_budget=budget)
    device = Device(seed)
    grid = held_out_grid()
    grid_features, grid_truth = device.features(grid), device.succeeds(grid)
    features, labels, tried = [], [], []
    classifier = train(np.empty((0, Device.FEATURES)), np.empty(0), params)
    stop = StopRule.of(params)
    while not stop.stopped:
        positions = device.scan()
        candidates = device.features(positions)
        first = None
        for scan_labels in range(min(params.labels_per_scan, stop.budget_left(len(labels)))):
            query = next_query(classifier, candidates, positions, SEED_POINT, np.array(tried), scan_labels, params,
                               rng=None if active else device.rng)
            first = first or query
            if query.index is None:
                break
            pick = query.index
            features.append(candidates[pick])
            tried.append(positions[pick])
            labels.append(device.outcome(positions[pick]))
            classifier = train(np.array(features), np.array(labels), params)
            if classifier.trained and balanced_accuracy(classifier.decision(grid_features) > 0, grid_truth) >= target:
                return len(labels)
        stop.scan(first, len(labels))
    return budget + 1


def test_active_learning_reaches_the_target_with_fewer_labels_than_random_sampling() -> None:
    budget, target, seeds = 40, 0.85, range(9)
    active = [labels_to_reach(seed, True, target, budget) for seed in seeds]
    random = [labels_to_reach(seed, False, target, budget) for seed in seeds]
    assert sum(count <= budget for count in active) >= 7, active
    assert np.median(active) < 0.8 * np.median(random), (active, random)


def separable_classifier() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features on a line, failures below 0, successes above: (features, labels, f of a probe line)."""
    features = np.linspace(-1.0, 1.0, 20)[:, None]
    labels = np.where(features[:, 0] > 0, 1, -1)
    return features, labels, np.linspace(-0.04, 0.04, 9)[:, None]


def test_query_is_the_candidate_nearest_the_boundary_skipping_far_and_tried_points() -> None:
    features, labels, probes = separable_classifier()
    classifier = train(features, labels)
    order = np.argsort(np.abs(classifier.decision(probes)))
    positions = np.column_stack([np.zeros(len(probes)), np.linspace(-0.15, 0.15, len(probes)), np.zeros(len(probes))])
    positions[order[0]] = [0.0, 0.0, 0.6]                  # the best candidate, but beyond the 0.5 m radius
    tried = positions[order[1]] + [0.0, 0.0, 0.005]        # the second best, 5 mm from a tried point
    query = next_query(classifier, probes, positions, SEED_POINT, tried[None])
    assert (query.index, query.reason, query.too_far, query.too_near) == (order[2], BOUNDARY, 1, 1)
    assert query.in_margin >= 1
    unskipped = next_query(classifier, probes, positions, SEED_POINT, np.empty((0, 3)),
                           params=ActiveParams(seed_radius_m=1.0))
    assert unskipped.index == order[0]


def test_seed_phase_tries_nearest_the_users_point_and_jumps_away_from_successes() -> None:
    distances = np.array([0.0, 0.02, 0.05, 0.09, 0.3, 0.6])
    positions = np.column_stack([np.zeros(6), distances, np.zeros(6)])
    features = np.zeros((6, 2))
    only_successes = train(features[:1], np.array([1]))
    only_failures = train(features[:1], np.array([-1]))
    assert not only_successes.trained and "needs a failure" in only_successes.reason
    assert next_query(only_failures, features, positions, SEED_POINT, np.empty((0, 3))) == Query(0, SEED, 0, 1, 0)
    assert next_query(only_failures, features, positions, SEED_POINT, positions[:1]).index == 1   # 1 cm skip
    assert next_query(only_successes, features, positions, SEED_POINT, positions[:1]).index == 3  # 8 cm skip
    assert next_query(only_failures, features, positions, SEED_POINT, positions[:5]).reason == NONE_ELIGIBLE
    spent = next_query(only_failures, features, positions, SEED_POINT, np.tile(positions[:1], (30, 1)))
    assert spent.reason == SEED_SPENT
    stop = StopRule.of(ActiveParams())
    assert stop.scan(spent, 30) and "seed phase spent" in stop.reason


def test_stop_rule_fires_after_quiet_scans_of_a_converged_classifier() -> None:
    features, labels, _ = separable_classifier()
    classifier = train(features, labels)
    # The candidates look exactly like labeled points: none is closer to the boundary than the support vectors.
    positions = np.zeros((len(features), 3))
    positions[:, 1] = np.linspace(-0.2, 0.2, len(features))
    converged = next_query(classifier, features, positions, SEED_POINT, np.empty((0, 3)))
    assert (converged.index, converged.reason, converged.in_margin) == (None, CONVERGED, 0)
    inside = next_query(classifier, np.array([[0.01]]), np.zeros((1, 3)), SEED_POINT, np.empty((0, 3)))
    assert inside.reason == BOUNDARY
    stop = StopRule(quiet_scans=3, label_budget=100)
    assert [stop.scan(query, 20) for query in (converged, converged, inside, converged, converged)] == [False] * 5
    assert stop.scan(converged, 20)
    assert stop.reason == "converged: no candidate inside the margin for 3 consecutive scans"


def test_stop_rule_fires_at_the_label_budget() -> None:
    stop = StopRule(quiet_scans=3, label_budget=10)
    assert not stop.scan(Query(4, BOUNDARY, 12), 9)
    assert stop.budget_left(9) == 1
    assert stop.scan(Query(4, BOUNDARY, 12), 10)
    assert stop.reason == "label budget reached (10 of 10 labels)"


def test_class_weights_are_failures_over_successes() -> None:
    labels = np.array([1] * 3 + [-1] * 12)
    assert class_weights(labels) == {-1: 1.0, 1: 4.0}
    features = np.random.default_rng(0).normal(size=(15, 4))
    svm = train(features, labels).svm
    assert svm is not None and list(svm.classes_) == [-1, 1] and list(svm.class_weight_) == [1.0, 4.0]


def test_no_classifier_before_both_outcomes() -> None:
    empty = train(np.empty((0, 3)), np.empty(0))
    assert not empty.trained and empty.reason == "needs a success and a failure (0 successes, 0 failures)"
    with pytest.raises(RuntimeError, match="no classifier yet: needs a success"):
        empty.decision(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="labels must be -1 or"):
        train(np.zeros((2, 3)), np.array([0, 1]))


def test_tune_returns_a_pair_from_the_grid() -> None:
    rng = np.random.default_rng(1)
    features = rng.normal(size=(40, 5))
    labels = np.where(np.linalg.norm(features[:, :2], axis=1) < 1.0, 1, -1)
    gammas, costs = (0.01, 0.3, 3.0), (0.1, 10.0)
    tuning = tune(features, labels, gammas, costs)
    assert tuning.gamma in gammas and tuning.cost in costs and 0.5 < tuning.score <= 1.0


def test_tune_refuses_a_single_class() -> None:
    with pytest.raises(ValueError, match="at least 2 successes and 2 failures, got 10 and 0"):
        tune(np.zeros((10, 3)), np.ones(10))


def test_best_point_is_the_dense_mode_not_the_mean_of_the_positives() -> None:
    rng = np.random.default_rng(2)
    dense_centre = np.array([0.0, 0.1, 0.0])
    dense = dense_centre + rng.normal(0.0, 0.005, (40, 3))
    wide = np.array([0.0, -0.05, 0.0]) + rng.normal(0.0, 0.06, (160, 3))
    failures = rng.uniform(-0.2, 0.2, (200, 3))
    positions = np.vstack([dense, wide, failures])
    decision = np.r_[np.ones(200), -np.ones(200)]
    assert np.linalg.norm(positions[:200].mean(axis=0) - dense_centre) > 0.1
    pick = best_point(positions, decision)
    assert pick.index is not None and pick.index < 40 and pick.positives == 200
    retry = best_point(positions, decision, failed=positions[pick.index][None])
    assert retry.index is not None and retry.index < 40 and retry.index != pick.index


def test_best_point_says_when_nothing_is_predicted_to_succeed() -> None:
    pick = best_point(np.zeros((5, 3)), -np.ones(5))
    assert pick.index is None and pick.reason.startswith("no predicted success")


def test_parameters_are_declared_with_units_and_checked() -> None:
    described = {name: (default, unit) for name, default, unit, _ in ActiveParams.describe()}
    assert described["seed_radius_m"] == (0.5, "m") and described["quiet_scans"] == (4, "scans")
    with pytest.raises(ValueError, match="must be > 0: gamma"):
        ActiveParams(gamma=0.0)


def test_with_few_labels_an_empty_margin_is_not_believed_the_nearest_to_the_boundary_is_asked() -> None:
    """Regression: a pair converged after 4 labels, 2 of each, in a launched set."""
    features, labels, _ = separable_classifier()
    few = np.array([0, 1, len(labels) - 2, len(labels) - 1])
    classifier = train(features[few], labels[few])
    positions = np.zeros((len(few), 3))
    positions[:, 1] = np.linspace(-0.2, 0.2, len(few))
    query = next_query(classifier, features[few], positions, SEED_POINT, np.empty((0, 3)))
    assert (query.reason, query.in_margin) == (BOUNDARY, 0) and query.index is not None
    believed = next_query(classifier, features[few], positions, SEED_POINT, np.empty((0, 3)),
                          params=ActiveParams(min_labels=4))
    assert believed.reason == CONVERGED


def test_an_empty_margin_of_a_classifier_that_predicts_no_success_is_not_believed() -> None:
    """Regression: living_light_off "converged" at 20 labels, 3 successes, none predicted on its scan."""
    features, labels, _ = separable_classifier()
    classifier = train(features, labels)
    failures_only = features[labels == -1]            # a scan whose candidates all look like failures
    positions = np.zeros((len(failures_only), 3))
    positions[:, 1] = np.linspace(-0.2, 0.2, len(failures_only))
    params = ActiveParams(min_labels=1)
    assert not np.any(classifier.decision(failures_only) > 0)
    query = next_query(classifier, failures_only, positions, SEED_POINT, np.empty((0, 3)), params=params)
    assert (query.reason, query.in_margin) == (BOUNDARY, 0)        # the margin is empty, and not believed
    assert query.index == int(np.argmin(np.abs(classifier.decision(failures_only))))
