"""The learning experiment's parts that need no simulator: the random twin's behavior, the ground
truth effects, the figures and the report (the experiment itself is a command with a report)."""
from __future__ import annotations

import json
import signal
import threading
from pathlib import Path

import numpy as np
import pytest

from executive.behavior import load_behavior
from experiments.cli import stop_on_signals
from experiments.learn import Experiment, Settings, State, Truth, twin_name
from experiments.learn_report import arm_figures, summarize, write_report
from experiments.pairs import PAIRS
from lcmtypes import ground_truth_t
from learning.store import LearnerStore
from rosco.bus import Bus
from rosco.errors import UserError


def trial(action: str, arm: str, n: int, tries: int, success: bool, **extra) -> dict:
    return {"pair": "living_light", "action": action, "arm": arm, "trial": n, "start": [2.5, 2.0, 0.0],
            "tries": tries, "success": success, **extra}


def test_the_random_twin_is_the_same_behavior_with_its_learning_node_renamed(tmp_path: Path):
    pair = PAIRS["living_light"]
    experiment = Experiment(Settings(["living_light"]), tmp_path / "report")
    path = experiment.twin_behavior(pair.first)
    twin = load_behavior(path)              # it validates, and its sub-machine file is found from the work folder
    original = load_behavior(Path("behaviors/learning/living_light_off.yaml"))
    nodes, originals = dict(twin.walk()), dict(original.walk())
    assert nodes["learned_swipe"].params["action"] == twin_name("living_light_off")
    assert nodes["learned_swipe"].params["complement"] == "living_light_on"
    assert set(nodes) == set(originals) and "situate/refine" in nodes    # the sub-machine was loaded
    assert path.parent == tmp_path / "report" / ".work" / "behaviors"


def test_effects_read_lights_and_drawers_from_the_ground_truth():
    off, on = PAIRS["living_light"].acts
    lights = {"living_room": False, "kitchen": True}
    assert off.effect.holds(lights, {}) and not on.effect.holds(lights, {})
    pull, push = PAIRS["bedroom_drawers"].acts
    drawers = {"bedroom_drawers": {"top": 0.29, "middle": 0.0, "bottom": 0.0}}
    assert pull.effect.holds({}, drawers) and not push.effect.holds({}, drawers)
    drawers["bedroom_drawers"]["top"] = 0.07           # neither pulled open nor pushed closed
    assert not pull.effect.holds({}, drawers) and not push.effect.holds({}, drawers)
    assert push.deployment == "bedroom_drawers_open"    # the push acts on the open drawer


def test_arm_figures_count_tries_only_of_successful_trials():
    trials = [trial("a", "learned", 1, 1, True), trial("a", "learned", 2, 2, True),
              trial("a", "learned", 3, 3, True), trial("a", "learned", 4, 4, False),
              trial("a", "learned", 5, 0, False, note="not run: base/navigate to the start pose failed 2 times")]
    figures = arm_figures(trials)         # the trial not run counts for no arm
    assert (figures["trials"], figures["first_try"], figures["within_2"], figures["success"]) == (4, 0.25, 0.5, 0.75)
    assert figures["tries_until_success"] == [1, 2, 3] and figures["failures"] == 1 and figures["not_run"] == 1
    # Regression: a success whose verdict failed (a stale tf refused the "after" snapshot) added
    # no label and was counted as neither a first nor a second try.
    unjudged = arm_figures([trial("a", "learned", 1, 0, True, run="report_result aborted: SensingError")])
    assert (unjudged["first_try"], unjudged["tries_until_success"]) == (1.0, [1])


def test_the_report_has_the_thesis_tables_with_the_baselines_beside_them(tmp_path: Path):
    state = State(vars(Settings(["living_light"], trials=2, budget=30, seed=7)) | {"arms": ["learned", "random",
                                                                                           "no_learning"]})
    state.steps["train:living_light_off"] = {"labels_at_stop": 21, "positives": 8, "negatives": 13,
                                             "converged": True, "stop_reason": "converged: ...", "wall_s": 300.0}
    state.steps["train:living_light_off_random"] = {"labels_at_stop": 21, "positives": 5, "negatives": 16}
    state.trials = [trial("living_light_off", "learned", 1, 1, True), trial("living_light_off", "learned", 2, 2, True),
                    trial("living_light_off", "random", 1, 1, False), trial("living_light_off", "random", 2, 1, True),
                    trial("living_light_off", "no_learning", 1, 1, False),
                    trial("living_light_off", "no_learning", 2, 1, False)]
    with LearnerStore("default", root=tmp_path / "store"):
        pass                                                # an empty store: no labels, no overlays
    summary = write_report(state, tmp_path / "report", tmp_path / "store")
    off = summary["actions"]["living_light_off"]
    assert (off["examples"], off["first_try"], off["within_2"]) == (21, 0.5, 1.0)
    assert off["baselines"]["random"]["first_try"] == 0.5 and off["baselines"]["no_learning"]["first_try"] == 0.0
    assert summary["first_try_success"] == 0.5 and summary["baseline_first_try_success"] == 0.0
    assert summary["wall_time"]["living_light"] == {"training_s": 300.0, "random_twins_s": 0.0, "trials_s": 0.0}
    assert json.loads((tmp_path / "report" / "summary.json").read_text()) == summary
    readme = (tmp_path / "report" / "README.md").read_text()
    assert "| Living room switch off (`living_light_off`) | 8 | 13 | 21 | converged: ... | 5 / 16 |" in readme
    assert "| Living room switch off | 1 | 1 | 0 | 0 | 50 % | 0 % |" in readme
    assert "- `living_light_off`, no learning, trial 2: failed" in readme          # each one that did not succeed
    assert summary["median_examples_to_converge"] == 21
    assert "seed 7" in readme
    assert "**Under way:** 2 of 4 training steps and 6 of 12 trials done" in readme
    assert (tmp_path / "report" / "trials.csv").read_text().count("\n") == 1 + len(state.trials)
    assert summarize(state)["actions"]["living_light_on"]["trials"] == 0       # not run yet: no figures


def test_user_style_pairs_get_tables_11_and_12_and_figures_of_their_own(tmp_path: Path):
    state = State(vars(Settings(["living_light", "living_rocker_tips"], trials=1, budget=30, seed=3))
                  | {"arms": ["learned", "no_learning"]})
    state.steps["train:living_light_off"] = {"labels_at_stop": 30, "positives": 9, "negatives": 21, "converged": False}
    state.steps["train:living_rocker_tips_on"] = {"labels_at_stop": 24, "positives": 10, "negatives": 14,
                                                  "converged": True}
    state.trials = [trial("living_light_off", "learned", 1, 1, True),
                    trial("living_rocker_tips_on", "learned", 1, 2, True)]
    with LearnerStore("default", root=tmp_path / "store"):
        pass
    summary = write_report(state, tmp_path / "report", tmp_path / "store")
    assert summary["actions"]["living_rocker_tips_on"]["authored"] == "user"
    hand, user = summary["by_authoring"]["hand"], summary["by_authoring"]["user"]
    assert (hand["first_try_success"], hand["median_examples_to_converge"]) == (1.0, None)
    assert (user["first_try_success"], user["within_2_tries"], user["median_examples_to_converge"]) == (0.0, 1.0, 24)
    assert summary["first_try_success"] == 0.5                      # over both
    readme = (tmp_path / "report" / "README.md").read_text()
    user_tables = readme[readme.index("## Table 11"):readme.index("## Overall")]
    assert "## Table 12" in user_tables and "`living_rocker_tips_on`" in user_tables
    assert "living_light_off" not in user_tables and "thesis: 98.5" in user_tables
    assert readme.index("## Table 9") < readme.index("## Table 10") < readme.index("## Table 11")


def test_going_on_needs_the_same_seed_and_budget_and_unknown_pairs_are_named(tmp_path: Path):
    out = tmp_path / "report"
    Experiment(Settings(["living_light"], seed=1, budget=40), out).state.save(out / ".work" / "state.json")
    with pytest.raises(UserError, match="seed 1 and budget 40 is under way there"):
        Experiment(Settings(["living_light"], seed=2, budget=40), out)
    Experiment(Settings(["living_light", "kitchen_light"], seed=1, budget=40), out)     # more pairs: fine
    with pytest.raises(UserError, match="no pair hall_light; known: living_light, kitchen_light"):
        Experiment(Settings(["hall_light"]), tmp_path / "other")


def test_going_on_tries_again_the_trials_that_were_not_run_and_only_those():
    state = State(vars(Settings(["living_light"], trials=2, budget=30, seed=7)))
    state.trials = [trial("living_light_off", "learned", 1, 1, True),
                    trial("living_light_off", "learned", 2, 0, False, note="aborted at situate"),
                    trial("living_light_off", "no_learning", 2, 0, False,
                          note="not run: base/navigate to the start pose failed 2 times")]
    assert not state.to_run("living_light_off", "learned", 1)
    assert not state.to_run("living_light_off", "learned", 2)          # it ran, and failed
    assert state.to_run("living_light_off", "no_learning", 1)          # never tried
    assert state.to_run("living_light_off", "no_learning", 2)          # not run: again
    assert state.trial("living_light_off", "no_learning", 2) is None and len(state.trials) == 2


def test_rough_points_lie_on_the_surface_seeded_and_as_far_off_as_asked(tmp_path: Path):
    act = PAIRS["living_light"].first
    points = [Experiment(Settings(["living_light"], seed=s, seed_error_cm=2.0), tmp_path / str(s)).rough_point(act)
              for s in range(200)]
    assert all(p[0] == 0.0 for p in points)                                  # on the plate
    spread = np.std(np.array(points)[:, 1:], axis=0)
    assert np.all((spread > 1.6) & (spread < 2.4)), spread
    again = Experiment(Settings(["living_light"], seed=3, seed_error_cm=2.0), tmp_path / "again").rough_point(act)
    assert again == points[3]
    assert Experiment(Settings(["living_light"], seed_error_cm=0.0), tmp_path / "exact").rough_point(act) == [0, 0, 0]


def test_every_pair_names_shipped_behaviors_whose_learning_nodes_are_its_actions():
    for pair in PAIRS.values():
        for act in pair.acts:
            nodes = [state for _, state in load_behavior(Path(act.behavior)).walk() if state.block.name == "learning"]
            assert [n.params["action"] for n in nodes] == [act.action], act.behavior
            assert nodes[0].params["complement"] == pair.complement(act).action, act.behavior
    on, off = PAIRS["living_rocker"].acts
    lights = {"living_room": True, "living_room/floor_lamp": True}
    assert on.effect.holds(lights, {}) and not off.effect.holds(lights, {})
    assert on.effect.describe() == "the floor lamp of the living room on"


def test_a_terminated_experiment_unwinds_as_ctrl_c_does_so_its_set_is_stopped():
    """Regression: SIGTERM (or SIGINT to a job a shell started in the background) left the set running."""
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.SIG_IGN)                 # as a background job inherits it
    try:
        stop_on_signals()
        for sig in (signal.SIGTERM, signal.SIGINT):
            with pytest.raises(KeyboardInterrupt):
                signal.raise_signal(sig)
    finally:
        signal.signal(signal.SIGTERM, before[0])
        signal.signal(signal.SIGINT, before[1])


def test_the_experiment_waits_for_a_simulator_still_loading_its_home():
    """Regression: a resumed run asked for the device's state at once, and died because the
    simulator (reported `running`) had not published yet; nothing at all is a clear error."""
    with Bus("test-truth") as bus, Bus("test-sim") as sim:
        truth = Truth(bus)
        with pytest.raises(RuntimeError, match="launch-logs"):
            truth.started(timeout=0.3)
        state = ground_truth_t()
        state.robot_pose.orientation = [0.0, 0.0, 0.0, 1.0]
        state.lights_json = json.dumps({"living_room": True})
        late = threading.Timer(0.5, sim.publish, ("sim/ground_truth", state))
        late.start()
        try:
            assert truth.started(timeout=10.0).lights == {"living_room": True}
        finally:
            late.cancel()
