"""`rosco bench learn`: one behavior pair learned from scratch, then executed from varied start
poses, against the no-learning baseline on the same poses (reduced: the experiment of tables 9
to 12 runs more pairs, trials and labels).

A private launched set (its own port and ROSCO_HOME, `--rtf max`, the simulator's default camera
errors) learns the living light pair: `living_light_off` is practised for `LABELS` labels (its
complement resets the light after every success). Then each trial drives the robot (base/navigate,
as practice does) to a start pose drawn near the deployment's parking pose (the tag in view;
seeded), runs the learned action
(`rosco learn run`), and counts its tries until the light went off; the light is switched back
on by the learned complement. The baseline, from the same pose, runs `behaviors/light_switch.yaml`,
which acts at the deployment's point. Success is the simulator's ground truth, read here only.
The per-step costs are measured on the scans the run stored.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from homes import site
from lcmtypes import ground_truth_t, navigate_goal_t
from learning.active import ActiveParams, train
from learning.features import patch_features
from learning.learner import Learner
from learning.store import LearnerStore
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import NAVIGATE
from rosco.clock import Clock
from rosco.images import decode_rgb
from rosco.launch.handle import launched

REPO = Path(__file__).resolve().parents[1]
DEPLOYMENT, ACTION, COMPLEMENT = "living_light", "living_light_off", "living_light_on"
LABELS = 10
DEFAULT_TRIALS = 3
SEED = 14
START_SPREAD_M, START_SPREAD_DEG = 0.3, 10.0
TIMEOUT_S = 900


def _rosco(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True, cwd=REPO,
                          env=env, timeout=TIMEOUT_S)


def _check(done: subprocess.CompletedProcess, what: str) -> subprocess.CompletedProcess:
    if done.returncode not in (0, 1):
        raise RuntimeError(f"{what} exited {done.returncode}: {done.stdout[-1500:]}{done.stderr[-1500:]}")
    return done


class Light:
    def __init__(self, bus: Bus) -> None:
        self.on: bool | None = None
        bus.subscribe("sim/ground_truth", ground_truth_t, self._truth)

    def _truth(self, msg: ground_truth_t) -> None:
        self.on = bool(json.loads(msg.lights_json)["living_room"])

    def settled(self) -> bool:
        """The light as the ground truth says now (after a moment for the last message)."""
        deadline = time.monotonic() + 2.0
        while self.on is None and time.monotonic() < deadline:
            time.sleep(0.05)      # a benchmark's own wait for its first message
        return bool(self.on)


def _drive(bus: Bus, pose: tuple[float, float, float]) -> None:
    """To a start pose on the map. (`rosco sim place` would teleport: on 2026-12-20 the first run
    after a teleport planned to a goal outside the map, from a stale tag frame: issue 15.)"""
    x, y, yaw_deg = pose
    goal = navigate_goal_t()
    goal.frame = "map"
    goal.pose.position = [x, y, 0.0]
    goal.pose.orientation = [0.0, 0.0, math.sin(math.radians(yaw_deg) / 2), math.cos(math.radians(yaw_deg) / 2)]
    client = ActionClient(bus, Clock(bus), NAVIGATE, lost_timeout=5.0)
    try:
        done = client.call(goal, timeout=TIMEOUT_S, server_timeout=10.0)
    finally:
        client.close()
    if done.status is not GoalStatus.SUCCEEDED:
        raise RuntimeError(f"base/navigate to the start pose {pose} ended {done.status}: {done.text}")


def _tries(store: LearnerStore, action: str, since: int) -> tuple[int, bool]:
    """Labels the run added and whether its last one was a success."""
    added = store.labels(action, since=since)
    return len(added), bool(added) and added[-1].label == 1


def _costs(store: LearnerStore) -> dict[str, float]:
    """feature, retrain and classification costs on the action's stored scans and labels."""
    scan = [s for s in store.scans(ACTION) if s.has_pixels][-1]
    image = decode_rgb(store.read_image(scan.id, "hires.jpg"))
    pixels = store.pixels(scan.id)
    started = time.perf_counter()
    patch_features(image, pixels)
    feature_ms = (time.perf_counter() - started) * 1e3 / len(pixels)
    data = store.dataset(ACTION, basis_version=scan.basis_version)
    gamma = Learner(store).scale_gamma(ACTION, scan.basis_version)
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
    trials = n or DEFAULT_TRIALS
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr, flush=True))
    rng = np.random.default_rng(SEED)
    x0, y0, yaw0 = site("default").robot_start.poses[DEPLOYMENT].xy_yaw
    home = tempfile.mkdtemp(prefix="rosco-bench-learn-")
    url = f"udpm://239.255.76.67:{int(rng.integers(20000, 60000))}?ttl=0"
    env = {**os.environ, "LCM_DEFAULT_URL": url, "ROSCO_HOME": home, "ROSCO_RTF": "max",
           "ROSCO_START_POSE": DEPLOYMENT}
    result: dict = {"benchmark": "learn", "pair": [ACTION, COMPLEMENT], "labels_practised": LABELS,
                    "trials": trials, "seed": SEED}
    started = time.monotonic()
    with launched("default", lcm_url=url, env={k: env[k] for k in ("ROSCO_HOME", "ROSCO_RTF", "ROSCO_START_POSE")}), \
            Bus("bench-learn", url) as bus:
        light = Light(bus)
        for action in (ACTION, COMPLEMENT):
            _check(_rosco(env, "learn", "init", f"behaviors/learning/{action}.yaml", "--deployment", DEPLOYMENT),
                   "learn init")
        practised = _check(_rosco(env, "learn", "practice", ACTION, "--labels", str(LABELS)), "learn practice")
        say(practised.stdout.strip().splitlines()[-1] if practised.stdout.strip() else practised.stderr[-500:])
        with LearnerStore("default", root=Path(home) / "learning") as store:
            stopped = store.stopped(ACTION)
            result["examples"] = store.label_count(ACTION)
            result["examples_to_converge"] = store.label_count(ACTION) if stopped else None
            result["stop_reason"] = stopped.stop_reason if stopped else f"not converged within {LABELS} labels"
        result["wall_s_training"] = round(time.monotonic() - started, 1)
        learned, baseline = [], []
        for trial in range(trials):
            pose = (x0 + rng.uniform(-1, 1) * START_SPREAD_M, y0 + rng.uniform(-1, 1) * START_SPREAD_M,
                    math.degrees(yaw0) + rng.uniform(-1, 1) * START_SPREAD_DEG)
            where = ",".join(f"{v:.2f}" for v in pose)
            for arm in ("learned", "baseline"):
                if not light.settled():
                    _check(_rosco(env, "learn", "run", COMPLEMENT), "reset")
                if not light.settled():
                    raise RuntimeError("the light could not be switched back on: the trials cannot go on")
                _drive(bus, pose)
                with LearnerStore("default", root=Path(home) / "learning") as store:
                    before = store.label_count(ACTION)
                if arm == "learned":
                    done = _rosco(env, "learn", "run", ACTION)
                    with LearnerStore("default", root=Path(home) / "learning") as store:
                        tries, _ = _tries(store, ACTION, before)
                    learned.append((tries, not light.settled()))
                else:
                    done = _rosco(env, "run", "--deployment", DEPLOYMENT)
                    baseline.append((1, not light.settled()))
                last = (done.stdout.strip().splitlines() or [done.stderr.strip()])[-1]
                say(f"trial {trial + 1} at {where}: {arm}: {'light off' if not light.on else 'light still on'}"
                    f"{f' after {learned[-1][0]} tries' if arm == 'learned' else ''} ({last})")
        with LearnerStore("default", root=Path(home) / "learning") as store:
            result.update(_costs(store))
    result["first_try_success"] = round(sum(t == 1 and ok for t, ok in learned) / trials, 3)
    result["within_2_tries"] = round(sum(t <= 2 and ok for t, ok in learned) / trials, 3)
    result["success"] = round(sum(ok for _, ok in learned) / trials, 3)
    result["baseline_first_try_success"] = round(sum(ok for _, ok in baseline) / trials, 3)
    result["wall_s_per_pair"] = round(time.monotonic() - started, 1)
    result["camera_errors"] = float(os.environ.get("ROSCO_CAMERA_ERRORS") or 1.0)
    return result
