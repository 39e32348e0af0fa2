"""Whether the bump detector tells the arm's own motion from a knock (services/gripper).

A private set (sim_bridge at real time in a test home, the arm service, the gripper service) on
its own LCM port ($LCM_DEFAULT_URL if set). The home has one wall, to the right of the right
hand when the arm reaches forward (REACH): free waves stay to the left of it, bumps swing into
it. Times are sim time. Real time, because the arm streams its commands at 100 Hz of sim time:
a simulator running faster than the arm process can follow gets a stuttering stream, and an
arm that stutters really does shake its palm.

- false_events_per_min_free_motion: n free-space waves of the right arm (seed SEED; shoulder
  lift and elbow between random poses clear of the wall, each move at 30-60 % of the joints'
  velocity limits), every one inside a bump wait at the service's default threshold; bump
  events on `gripper/events` while they run, per minute of waving.
- free_motion_bump_peak_mps2: the highest bump level (`gripper/right/signals`) in the waves,
  against the default threshold; free_motion_uncompensated_peak_mps2: the same accelerometer
  samples through the same filter without subtracting the commanded motion.
- bump_detect_ms: the arm swings the hand into the wall as fast as its limits allow; from the impact to
  the bump event. The impact is the first joint state in which the swinging joint has lost a
  fifth of its top speed (the wall stopping it), so a detection a few ms before the slowdown
  shows up in the joint states is negative.
"""
from __future__ import annotations

import collections
import sys
import tempfile
from pathlib import Path

import numpy as np
import pybullet as p
import yaml

from benchmarks import processes
from lcmtypes import accelerometer_t, gripper_event_t, gripper_signals_t, joint_state_t
from pr2_description import ARM_JOINTS, TOOL_FRAMES, TUCK_PRESETS, joint_limits
from rosco.actions import GoalStatus
from rosco.bus import Bus
from rosco.clock import Clock
from services.arm.client import ArmClient
from services.arm.trajectory import key_frame_path, timing_problem
from services.gripper.client import Gripper
from services.gripper.detect import DEFAULT_BUMP_MPS2, BumpDetector
from sim_bridge import robot

DEFAULT_N = 20
SEED = 13
SIDE = "right"
ARM = ARM_JOINTS[SIDE]
PAN = ARM[0]
ROBOT_AT = (2.5, 2.0)
REACH = [-0.3, 0.5, 0.0, -0.3, 0.0, -0.2, 0.0]   # hand forward at 0.54 m, level
WALL_CLEARANCE_M = 0.06                            # from the open right fingertip to the wall
SWING_RAD = 0.6                                    # into the wall, as fast as the arm's limits allow
WAVE_RANGES = {"r_shoulder_pan_joint": (-0.2, 0.1), "r_shoulder_lift_joint": (-0.1, 0.5),
               "r_elbow_flex_joint": (-1.2, -0.3)}   # the hand stays left of REACH: clear of the wall
TARGETS = {"false_events_per_min_free_motion": 0.0, "bump_detect_ms_p50": 100.0}


def write_home(folder: Path) -> Path:
    """A floor and a short wall to the right of the hand at REACH (PyBullet's FK of the URDF)."""
    client = p.connect(p.DIRECT)
    try:
        pr2 = robot.load_pr2(client, (*ROBOT_AT, 0.0), 0.0, fixed_base=True)
        pr2.reset_joints(TUCK_PRESETS["l_arm_tucked"])
        pr2.reset_joints(dict(zip(ARM, REACH)))
        xyz, quat = p.getLinkState(pr2.body_id, pr2.link_index[TOOL_FRAMES[SIDE]], physicsClientId=client)[4:6]
    finally:
        p.disconnect(client)
    rotation = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    forward, left = rotation[:, 0], rotation[:, 1]
    thickness = 0.1
    offset = 0.045 + 0.011 + WALL_CLEARANCE_M + thickness / 2   # open finger + fingertip + clearance
    ends = [np.asarray(xyz) + along * forward - offset * left for along in (-0.15, 0.15)]
    home = {"format": 1, "name": "tactile_bench", "floor": {"size": [9.0, 8.0], "center": [4.5, 4.0]},
            "mechanisms": [], "walls": [{"from": [float(v) for v in ends[0][:2]],
                                         "to": [float(v) for v in ends[1][:2]], "thickness": thickness}]}
    (folder / "home.yaml").write_text(yaml.safe_dump(home))
    site = {"format": 1, "name": "tactile_bench", "robot_start": {"default": {"xyz": [*ROBOT_AT, 0.0]}}}
    (folder / "site.yaml").write_text(yaml.safe_dump(site))
    return folder / "home.yaml"


class Rig:
    """The set as the benchmark hears it: joint states, bump events, signals, raw accelerometer."""

    def __init__(self, bus: Bus, clock: Clock) -> None:
        self.clock = clock
        self.arm = ArmClient(bus, clock, server_timeout=60, lost_timeout=5.0)
        self.gripper = Gripper(bus, clock)
        self.states: collections.deque[joint_state_t] = collections.deque(maxlen=6000)
        self.events: list[gripper_event_t] = []
        self.signals: list[gripper_signals_t] = []
        self.raw: list[tuple[float, float]] = []     # stamp, uncompensated bump level
        self._raw_filter = BumpDetector()
        bus.subscribe("joint_states", joint_state_t, self.states.append, queue_capacity=1000)
        bus.subscribe("gripper/events", gripper_event_t, self.events.append, queue_capacity=1000)
        bus.subscribe(f"gripper/{SIDE}/signals", gripper_signals_t, self.signals.append, queue_capacity=1000)
        bus.subscribe(f"gripper/{SIDE}/accel", accelerometer_t, self._on_accel, queue_capacity=1000)

    def _on_accel(self, msg: accelerometer_t) -> None:
        samples = np.array(msg.samples, dtype=float).reshape(-1, 3)
        newest = msg.header.utime / 1e6
        for age, sample in zip(range(len(samples) - 1, -1, -1), samples):
            stamp = newest - age * msg.sample_period_s
            self.raw.append((stamp, self._raw_filter.update(stamp, sample).magnitude))

    def close(self) -> None:
        self.arm.close()
        self.gripper.shutdown()

    def move(self, key_frames: list[tuple[float, dict[str, float]]], timeout: float = 60.0) -> None:
        done = self.arm.move_joints(key_frames, timeout=timeout)
        if done.status is not GoalStatus.SUCCEEDED:
            raise RuntimeError(f"the arm did not move: {done.text}")

    def position(self, joint: str) -> float:
        last = self.states[-1]
        return last.position[list(last.name).index(joint)]


def _wave(rng: np.random.Generator, limits: dict, start: dict[str, float]) -> list[tuple[float, dict[str, float]]]:
    """Four moves between random poses of WAVE_RANGES, each at 30-60 % of the velocity limits,
    slowed as a whole where the arm's acceleration and jerk limits need it (as the arm would
    tell a user: "allow at least ... s")."""
    poses, times, t, here = [], [], 0.0, dict(start)
    for _ in range(4):
        there = {name: float(rng.uniform(*span)) for name, span in WAVE_RANGES.items()}
        fraction = rng.uniform(0.3, 0.6)
        # a move that starts and ends at rest peaks at 1.5x its mean speed
        t += max(max(1.5 * abs(there[n] - here[n]) / (fraction * limits[n].velocity) for n in there), 0.2)
        poses.append(there)
        times.append(t)
        here = there
    names = list(WAVE_RANGES)
    rows = np.array([[pose[n] for n in names] for pose in poses])
    scale = 1.0
    while timing_problem(key_frame_path(names, np.array([start[n] for n in names]),
                                        [scale * t for t in times], rows, limits)):
        scale *= 1.1
    return [(round(scale * t, 3), pose) for t, pose in zip(times, poses)]


def measure_waves(rig: Rig, n: int, rng: np.random.Generator, say) -> tuple[int, float, list[tuple[float, float]]]:
    """(bump events, s of waving, [(start, end)] sim-time windows of the waves)."""
    limits = joint_limits()
    events, seconds, windows = 0, 0.0, []
    for k in range(n):
        start = {name: rig.position(name) for name in WAVE_RANGES}
        frames = _wave(rng, limits, start)
        first = len(rig.events)
        watch = rig.gripper.start_wait(SIDE, ["bump"], server_timeout=30)
        begin = rig.clock.now()
        rig.move(frames)
        end = rig.clock.now()
        watch.cancel()
        watch.wait(10)
        bumps = [e for e in rig.events[first:] if e.kind == "bump" and e.side == SIDE
                 and begin <= e.header.utime / 1e6 <= end]
        events += len(bumps)
        seconds += end - begin
        windows.append((begin, end))
        say(f"wave {k + 1}/{n}: {end - begin:.1f} s, {len(bumps)} bump events")
    return events, seconds, windows


def _impact(rig: Rig, since: float) -> float | None:
    """The first joint state after `since` in which the swing lost a fifth of its top speed."""
    top = 0.0
    for state in list(rig.states):
        stamp = state.header.utime / 1e6
        if stamp < since:
            continue
        speed = abs(state.velocity[list(state.name).index(PAN)])
        top = max(top, speed)
        if top > 0.5 and speed < 0.8 * top:
            return stamp
    return None


def measure_bumps(rig: Rig, n: int, say) -> tuple[list[float], int]:
    """Detection delays (s) of the bumps detected, and how many swings were not detected."""
    delays, missed = [], 0
    fastest = key_frame_path([PAN], np.array([REACH[0]]), [0.01], np.array([[REACH[0] - SWING_RAD]]), joint_limits())
    swing_s = round(fastest.duration + 0.005, 3)
    for k in range(n):
        rig.move([(2.0, dict(zip(ARM, REACH)))])
        watch = rig.gripper.start_wait(SIDE, ["bump"], timeout_s=5.0, server_timeout=30)
        begin = rig.clock.now()
        swing = rig.arm.move_joints([(swing_s, {PAN: REACH[0] - SWING_RAD})], wait=False)
        watch.wait(30)
        outcome = rig.gripper.event_outcome(watch)
        swing.cancel()
        swing.wait(10)
        rig.clock.sleep(0.3)                   # the joint states after the impact are in
        impact = _impact(rig, begin)
        if not outcome.detected or impact is None:
            missed += 1
            say(f"bump {k + 1}/{n}: not detected ({outcome.text})")
            continue
        delays.append(outcome.stamp - impact)
        say(f"bump {k + 1}/{n}: {outcome.magnitude:.1f} m/s2, {1e3 * (outcome.stamp - impact):.0f} ms after the impact")
    return delays, missed


def _peak(samples: list[tuple[float, float]], windows: list[tuple[float, float]]) -> float:
    inside = [level for stamp, level in samples if any(a <= stamp <= b for a, b in windows)]
    return round(max(inside), 2) if inside else 0.0


def run(n: int | None = None, quiet: bool = False) -> dict:
    waves = n or DEFAULT_N
    bumps = max(3, waves // 4)
    rng = np.random.default_rng(SEED)
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr))
    with tempfile.TemporaryDirectory() as folder:
        home = write_home(Path(folder))
        with processes.private_set([["-m", "sim_bridge", "--rtf", "1", "--seed", str(SEED), "--home", str(home)],
                                    ["-m", "services.arm"], ["-m", "services.gripper"]],
                                   env={"ROSCO_START_POSE": None}) as url:
            with Bus("bench-tactile", url) as bus:
                clock = Clock(bus)
                rig = Rig(bus, clock)
                try:
                    if not clock.wait_for_sim(60):
                        raise RuntimeError("no sim clock from the bridge")
                    rig.move([(2.0, dict(zip(ARM, REACH)))], timeout=120)
                    false_events, seconds, windows = measure_waves(rig, waves, rng, say)
                    delays, missed = measure_bumps(rig, bumps, say)
                finally:
                    rig.close()
    signals = [(s.header.utime / 1e6, s.bump) for s in rig.signals]
    result = {
        "benchmark": "tactile", "seed": SEED, "waves": waves, "wave_s_total": round(seconds, 1),
        "false_events": false_events,
        "false_events_per_min_free_motion": round(false_events / (seconds / 60.0), 2) if seconds else None,
        "free_motion_bump_peak_mps2": _peak(signals, windows),
        "free_motion_uncompensated_peak_mps2": _peak(rig.raw, windows),
        "bump_threshold_mps2": DEFAULT_BUMP_MPS2,
        "bumps": bumps, "bumps_detected": len(delays), "bumps_missed": missed,
        "bump_detect_ms_p50": round(float(np.median(delays)) * 1e3, 1) if delays else None,
        "bump_detect_ms_max": round(float(np.max(delays)) * 1e3, 1) if delays else None,
    }
    result["targets_met"] = (result["false_events_per_min_free_motion"] == 0.0 and not missed
                             and result["bump_detect_ms_p50"] is not None
                             and result["bump_detect_ms_p50"] <= TARGETS["bump_detect_ms_p50"])
    return result
