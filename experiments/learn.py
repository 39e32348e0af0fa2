"""`rosco experiment learn`: behavior pairs learned from scratch, then executed from random start
poses, against two baselines on the same poses (thesis tables 9 to 12).

One launched set (its own LCM port and ROSCO_HOME, `--rtf max`, camera errors and navigation
noise as the simulator has them by default) runs every step, each a `rosco` command as a user
would type it:

1. init: each action of a pair with `rosco learn init`, and its random-sampling twin (the same
   behavior, its learning node renamed `<action>_random`, made with `--query random`).
2. training: `rosco learn practice` of each action until its stop rule fires (or the label
   budget); then of each twin, for as many labels as its action took (the same budget).
3. trials: per action, `trials` start poses drawn around the deployment's parking pose. From
   each, three arms: the learned action (`rosco learn run`), its random twin, and no learning
   (`rosco learn run --mode baseline`: once at the user's point). Before each arm the device is
   reset with the learned complement if its effect is already there, and the robot drives to
   the start pose (base/navigate, with the base's odometry noise).

Success is the simulator's ground truth (sim/ground_truth), read by this process only. Every
step's result goes to `<work>/state.json` at once, so an interrupted experiment goes on where it
stopped when started again with the same output folder; the report is rewritten after each step.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
import time
import zlib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from experiments.pairs import PAIRS, Act, Pair
from homes import site
from lcmtypes import ground_truth_t, navigate_goal_t, tuck_goal_t
from learning.store import LearnerStore
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.channels import NAVIGATE, TUCK
from rosco.errors import UserError
from rosco.files import write_file_atomically
from rosco.launch.handle import launched

REPO = Path(__file__).resolve().parents[1]
ARMS = ("learned", "random", "no_learning")
START_SPREAD_M, START_SPREAD_DEG = 0.4, 15.0     # start poses: the tag stays in the head camera's view
RESETS = 3                   # complement runs to undo an effect before a trial gives up
DRIVES = 2                   # navigate goals to a start pose before the trial is not run
PRACTICES = 3                # practice commands that end in an error before an action's training is given up
PER_LABEL_S = 240.0          # a practice command's timeout: this per label, and ...
COMMAND_S = 900.0            # ... any other command's
TRUTH_WAIT_S = 5.0
# Processes report `running` before the simulator has loaded its home (about 10 s on 2 cores).
SIM_START_S = 120.0


@dataclass
class Settings:
    pairs: list[str]
    trials: int = 10
    budget: int = 100            # labels per action at most (the stop rule's own budget is the same)
    seed: int = 0
    arms: tuple[str, ...] = ARMS
    random_baseline: bool = True
    seed_error_cm: float = 2.0   # the user's rough point: this far off the deployment's (σ per axis, on the surface)
    rtf: str = "max"             # the simulator's real-time factor


@dataclass
class State:
    """Everything measured so far; saved after every step."""

    settings: dict[str, Any]
    steps: dict[str, dict[str, Any]] = field(default_factory=dict)     # "init:<action>", "train:<action>"
    trials: list[dict[str, Any]] = field(default_factory=list)

    @classmethod
    def load(cls, path: Path, settings: Settings) -> "State":
        if not path.exists():
            return cls(asdict(settings))
        saved = json.loads(path.read_text())
        if saved["settings"]["seed"] != settings.seed or saved["settings"]["budget"] != settings.budget:
            raise UserError(f"{path}: an experiment with seed {saved['settings']['seed']} and budget "
                            f"{saved['settings']['budget']} is under way there; give another -o folder, or the "
                            f"same --seed and --budget to go on with it")
        saved["settings"] = asdict(settings)
        return cls(**saved)

    def save(self, path: Path) -> None:
        write_file_atomically(path, (json.dumps(asdict(self), indent=1) + "\n").encode())

    def trial(self, action: str, arm: str, n: int) -> dict[str, Any] | None:
        return next((t for t in self.trials if (t["action"], t["arm"], t["trial"]) == (action, arm, n)), None)

    def to_run(self, action: str, arm: str, n: int) -> bool:
        """Whether that trial is still to run: never tried, or not run (the device could not be
        reset, the start pose not reached), which is dropped here to be tried again."""
        done = self.trial(action, arm, n)
        if done is None:
            return True
        if str(done.get("note", "")).startswith("not run"):
            self.trials.remove(done)
            return True
        return False


class Truth:
    """The newest sim/ground_truth (lights and mechanism states)."""

    def __init__(self, bus: Bus) -> None:
        self._cond = threading.Condition()
        self.count = 0
        self.lights: dict[str, bool] = {}
        self.mechanisms: dict[str, dict[str, Any]] = {}
        self.robot: tuple[float, float, float] | None = None
        bus.subscribe("sim/ground_truth", ground_truth_t, self._on)

    def _on(self, msg: ground_truth_t) -> None:
        lights = json.loads(msg.lights_json)
        mechanisms = {m.name: json.loads(m.state_json) for m in msg.mechanisms}
        x, y = msg.robot_pose.position[:2]
        qx, qy, qz, qw = msg.robot_pose.orientation
        with self._cond:
            self.lights, self.mechanisms = lights, mechanisms
            self.robot = (x, y, math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)))
            self.count += 1
            self._cond.notify_all()

    def started(self, timeout: float = SIM_START_S) -> "Truth":
        """Once the simulator has published its first state: a resumed run asks for it at once."""
        with self._cond:
            if not self._cond.wait_for(lambda: self.count > 0, timeout):
                raise RuntimeError(f"no sim/ground_truth within {timeout:g} s of launching: "
                                   f"see the simulator's log in the work folder's launch-logs/")
        return self

    def fresh(self) -> "Truth":
        """After two newer messages than now: the state after whatever just ended."""
        with self._cond:
            target = self.count + 2
            if not self._cond.wait_for(lambda: self.count >= target, TRUTH_WAIT_S):
                raise RuntimeError(f"no sim/ground_truth for {TRUTH_WAIT_S:g} s: is the simulator running?")
        return self

    def holds(self, act: Act) -> bool:
        self.fresh()
        with self._cond:
            return act.effect.holds(self.lights, self.mechanisms)


class Experiment:
    def __init__(self, settings: Settings, out: Path, work: Path | None = None,
                 say: Callable[[str], None] = print) -> None:
        unknown = [p for p in settings.pairs if p not in PAIRS]
        if unknown:
            raise UserError(f"--pairs: no pair {', '.join(unknown)}; known: {', '.join(PAIRS)}")
        if settings.trials < 0 or settings.budget < 2:
            raise UserError("--trials must be 0 or more and --budget 2 or more")
        self.settings, self.out, self.say = settings, out, say
        self.work = (work or out / ".work").resolve()
        self.home = self.work / "home"
        self.state_path = self.work / "state.json"
        self.pairs: list[Pair] = [PAIRS[p] for p in settings.pairs]
        self.state = State.load(self.state_path, settings)
        rng = np.random.default_rng(settings.seed)
        self.url = f"udpm://239.255.76.67:{int(rng.integers(20000, 60000))}?ttl=0"
        # The random twins' behaviors live in the work folder: the executive must be allowed to run them.
        self.launch_env = {"ROSCO_HOME": str(self.home), "ROSCO_RTF": settings.rtf,
                           "ROSCO_BEHAVIOR_PATH": str(self.work / "behaviors"),
                           "ROSCO_START_POSE": self.pairs[0].first.deployment}
        self.env = {**os.environ, "LCM_DEFAULT_URL": self.url, **self.launch_env}

    # -- running -----------------------------------------------------------------------------
    def run(self, on_step: Callable[[State], None] = lambda state: None) -> State:
        self.work.mkdir(parents=True, exist_ok=True)
        self.on_step = on_step
        with launched("default", lcm_url=self.url, env=self.launch_env, log_dir=self.work / "launch-logs"), \
                Bus("experiment-learn", self.url) as bus:
            self.bus, self.truth = bus, Truth(bus).started()
            for pair in self.pairs:
                self._init(pair)
                for act in pair.acts:
                    self._train(act.action, act, pair)
                if self.settings.random_baseline:
                    for act in pair.acts:
                        self._train(twin_name(act.action), act, pair, labels=self._examples(act.action))
                for act in pair.acts:
                    for n in range(1, self.settings.trials + 1):
                        for arm in self.settings.arms:
                            if arm == "random" and not self.settings.random_baseline:
                                continue
                            self._trial(pair, act, arm, n)
        return self.state

    def _step_done(self, key: str, record: dict[str, Any]) -> None:
        self.state.steps[key] = record
        self.state.save(self.state_path)
        self.on_step(self.state)

    def _rosco(self, *args: str, timeout: float = COMMAND_S, check: bool = True) -> subprocess.CompletedProcess:
        """A `rosco` command; with `check`, one that errs (exit 2 and up) stops the experiment."""
        done = subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True, cwd=REPO,
                              env=self.env, timeout=timeout)
        if check and done.returncode not in (0, 1):
            raise RuntimeError(f"rosco {' '.join(args)} exited {done.returncode}: "
                               f"{done.stdout[-1500:]}{done.stderr[-1500:]}")
        return done

    def _init(self, pair: Pair) -> None:
        for act in pair.acts:
            for action, query in ((act.action, "active"), (twin_name(act.action), "random")):
                key = f"init:{action}"
                if key in self.state.steps or (query == "random" and not self.settings.random_baseline):
                    continue
                behavior = REPO / act.behavior if query == "active" else self.twin_behavior(act)
                if self._known(action):       # made before an interruption, not yet recorded
                    self._step_done(key, {"behavior": str(behavior), "query": query})
                    continue
                point = self.rough_point(act)
                done = self._rosco("learn", "init", str(behavior), "--deployment", act.deployment,
                                   "--query", query, "--seed=" + ",".join(f"{v:.2f}" for v in point))
                if done.returncode:
                    raise RuntimeError(f"learn init {action}: {done.stdout[-800:]}{done.stderr[-800:]}")
                self.say(done.stdout.strip())
                self._step_done(key, {"behavior": str(behavior), "query": query, "seed_point_cm": point})

    def twin_behavior(self, act: Act) -> Path:
        """The behavior with its learning node renamed to the twin action (same complement), and its
        sub-machine files made absolute: it lives in the work folder."""
        source = REPO / act.behavior
        spec = yaml.safe_load(source.read_text())
        _retarget(spec, source.parent, act.action, twin_name(act.action))
        path = self.work / "behaviors" / f"{twin_name(act.action)}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        write_file_atomically(path, (f"# made by rosco experiment learn from {act.behavior}\n"
                                     + yaml.safe_dump(spec, sort_keys=False)).encode())
        return path

    def _examples(self, action: str) -> int:
        return int(self.state.steps[f"train:{action}"]["labels_at_stop"])

    def _train(self, action: str, act: Act, pair: Pair, labels: int | None = None) -> None:
        key = f"train:{action}"
        if key in self.state.steps:
            return
        limit = labels if labels is not None else self.settings.budget
        started = time.monotonic()
        errors: list[str] = []
        for _ in range(PRACTICES):        # practice goes on from the store after an error
            with self._store() as store:
                budget = limit - store.label_count(action)
                if budget <= 0 or store.stopped(action):
                    break
            # The device as the action expects it: a try on a light already off would be labelled a
            # failure wherever it acted (a run of 2026-12-20 practised switching on a light left on).
            unready = self._reset(pair, act)
            if unready is not None:
                errors.append(unready)
                break
            self.say(f"practising {action} ({budget} labels at most) ...")
            done = self._rosco("learn", "practice", action, "--labels", str(budget),
                               timeout=PER_LABEL_S * budget + COMMAND_S, check=False)
            text = ((done.stdout + done.stderr).strip().splitlines() or [""])[-1]
            self.say(text)
            if done.returncode == 0:
                break
            errors.append(text[-600:])
        with self._store() as store:
            stopped = store.stopped(action)
            labels_now = store.labels(action)
        reason = (stopped.stop_reason if stopped else f"the budget: {limit} labels" if len(labels_now) >= limit
                  else f"practice failed {len(errors)} times (last: {errors[-1]})" if errors
                  else "practice ended before its stop rule or budget")
        record = {"labels_at_stop": len(labels_now), "positives": sum(l.label == 1 for l in labels_now),
                  "negatives": sum(l.label == -1 for l in labels_now), "stop_reason": reason,
                  "converged": bool(stopped and stopped.stop_reason.startswith("converged")),
                  "wall_s": round(time.monotonic() - started, 1), "budget": limit, "practice_errors": errors}
        self._step_done(key, record)

    def _trial(self, pair: Pair, act: Act, arm: str, n: int) -> None:
        if not self.state.to_run(act.action, arm, n):
            return
        pose = self._start_pose(act, n)
        started = time.monotonic()
        record: dict[str, Any] = {"pair": pair.name, "action": act.action, "arm": arm, "trial": n,
                                  "start": [round(v, 3) for v in pose]}
        reset = self._reset(pair, act)
        drive = self._drive(pose) if reset is None else None
        if reset is not None or drive is not None:
            record.update(success=False, tries=0, note=reset or drive)
        else:
            truth = self.truth.fresh().robot
            record["start_true"] = [round(v, 3) for v in truth] if truth else None
            action = twin_name(act.action) if arm == "random" else act.action
            with self._store() as store:
                before = store.label_count(action)
            args = ["learn", "run", action] + (["--mode", "baseline"] if arm == "no_learning" else [])
            done = self._rosco(*args, check=False)      # a run that errs is a trial that failed
            with self._store() as store:
                added = store.labels(action, since=before)
            success = self.truth.holds(act)
            record.update(success=success, tries=1 if arm == "no_learning" else len(added),
                          verdicts=[l.label for l in added],
                          run=((done.stdout + done.stderr).strip().splitlines() or [""])[-1][-200:])
        record["wall_s"] = round(time.monotonic() - started, 1)
        self.say(f"{act.action} trial {n} {arm}: {'success' if record['success'] else 'failure'} "
                 f"after {record['tries']} tries ({record.get('note') or record.get('run', '')})")
        self.state.trials.append(record)
        self.state.save(self.state_path)
        self.on_step(self.state)

    def _reset(self, pair: Pair, act: Act) -> str | None:
        """Undoes the action's effect with its learned complement; None when the device is ready."""
        other = pair.complement(act)
        for _ in range(RESETS):
            if not self.truth.holds(act):
                return None
            self._rosco("learn", "run", other.action, check=False)
        return None if not self.truth.holds(act) else (
            f"not run: {act.effect.describe()} already, and {other.action} could not undo it in {RESETS} runs")

    def rough_point(self, act: Act) -> list[float]:
        """The user's rough point in the task frame (cm): on the surface (x 0), off in y and z by
        seed_error_cm (σ); the same for an action and its twin."""
        rng = np.random.default_rng([self.settings.seed, zlib.crc32(act.action.encode()), 1])
        y, z = rng.normal(0.0, self.settings.seed_error_cm, 2)
        return [0.0, round(float(y), 2), round(float(z), 2)]

    def _start_pose(self, act: Act, n: int) -> tuple[float, float, float]:
        """Seeded by the experiment's seed, the action and the trial: the same for every arm."""
        x0, y0, yaw0 = site("default").robot_start.poses[act.deployment].xy_yaw
        rng = np.random.default_rng([self.settings.seed, zlib.crc32(act.action.encode()), n])
        dx, dy, dyaw = rng.uniform(-1.0, 1.0, 3)
        return (x0 + dx * START_SPREAD_M, y0 + dy * START_SPREAD_M, math.degrees(yaw0) + dyaw * START_SPREAD_DEG)

    def _drive(self, pose: tuple[float, float, float]) -> str | None:
        """To the start pose; None once there, else why not (the trial is then not run)."""
        x, y, yaw_deg = pose
        goal = navigate_goal_t()
        goal.frame = "map"
        goal.pose.position = [x, y, 0.0]
        goal.pose.orientation = [0.0, 0.0, math.sin(math.radians(yaw_deg) / 2), math.cos(math.radians(yaw_deg) / 2)]
        # An aborted run may have left an arm out, and the base drives only tucked.
        tuck = tuck_goal_t()
        tuck.tuck_left = tuck.tuck_right = True
        tucker = ActionClient(self.bus, Clock(self.bus), TUCK, lost_timeout=5.0)
        try:
            tucked = tucker.call(tuck, timeout=COMMAND_S, server_timeout=10.0)
        finally:
            tucker.close()
        if tucked.status is not GoalStatus.SUCCEEDED:
            return f"not run: arm/tuck before driving to the start pose ended " \
                   f"{tucked.status.name if tucked.status else 'LOST'} ({tucked.text})"
        client = ActionClient(self.bus, Clock(self.bus), NAVIGATE, lost_timeout=5.0)
        try:
            for _ in range(DRIVES):
                done = client.call(goal, timeout=COMMAND_S, server_timeout=10.0)
                if done.status is GoalStatus.SUCCEEDED:
                    return None
                self.say(f"base/navigate to the start pose ended {done.status.name if done.status else 'LOST'}: "
                         f"{done.text}")
        finally:
            client.close()
        return f"not run: base/navigate to the start pose failed {DRIVES} times (last: {done.text})"

    def _known(self, action: str) -> bool:
        if not (self.home / "learning" / "default").exists():
            return False
        with self._store() as store:
            return action in {a.name for a in store.actions()}

    def _store(self) -> LearnerStore:
        return LearnerStore("default", root=self.home / "learning")


def twin_name(action: str) -> str:
    """The random-sampling twin of an action: the same behavior, its own labels."""
    return f"{action}_random"


def _retarget(node: Any, folder: Path, action: str, twin: str) -> None:
    """In place: learning nodes of `action` renamed to `twin`; relative sub-machine files absolute."""
    if isinstance(node, dict):
        params = node.get("params")
        if isinstance(params, dict):
            if node.get("block") == "learning" and params.get("action") == action:
                params["action"] = twin
            if isinstance(params.get("file"), str) and not Path(params["file"]).is_absolute():
                params["file"] = str((folder / params["file"]).resolve())
        for value in node.values():
            _retarget(value, folder, action, twin)
    elif isinstance(node, list):
        for value in node:
            _retarget(value, folder, action, twin)
