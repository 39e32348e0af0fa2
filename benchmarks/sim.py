"""Speed of the simulator: raw PyBullet vs. the full bridge, and camera snapshot cost.

raw_pybullet_rtf: the default home and the PR2 stepping at the bridge's physics rate with
nothing else (the robot held where the bridge holds it: its base by a constraint, its joints
by PyBullet motors, so neither run compares a resting, sleeping robot with a working one). bridge_rtf: the bridge itself, in this process, with every default publisher
(on a private LCM port) and its servo loops, no camera streaming, run as fast as it can.

Where the bridge's time goes in that run, per second of sim time (ms): `physics_ms`
(stepSimulation), `sensors_lcm_ms` (building, encoding and publishing every sensor
message, the laser's ray cast included) and `tick_ms` (the rest: commands, servo loops and
counterbalance, base, mechanisms, gripper sensing).
"""
from __future__ import annotations

import os
import random
import threading
import time

import numpy as np
import pybullet as p

from pr2_description import joint_limits
from rosco.bus import Bus
from rosco.channels import PHYSICS_HZ
from sim_bridge import robot
from sim_bridge.bridge import SimBridge
from sim_bridge.world import Home

DEFAULT_SIM_SECONDS = 10.0
SNAPSHOTS = 3


def _raw_rtf(sim_seconds: float) -> float:
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(1.0 / PHYSICS_HZ, physicsClientId=client)
        home = Home(client, "default")
        start = home.site.robot_start.default.xyz
        pr2 = robot.load_pr2(client, (start[0], start[1], 0.0))
        hold = p.createConstraint(pr2.body_id, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                  [start[0], start[1], 0.0], physicsClientId=client)
        p.changeConstraint(hold, maxForce=3000.0, physicsClientId=client)
        joints = [pr2.joint_index[n] for n in pr2.movable_joints]
        limits = joint_limits()
        p.setJointMotorControlArray(pr2.body_id, joints, p.POSITION_CONTROL, targetPositions=[0.0] * len(joints),
                                    forces=[limits[n].effort for n in pr2.movable_joints],
                                    physicsClientId=client)
        steps = int(sim_seconds * PHYSICS_HZ)
        start = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=client)
        return sim_seconds / (time.perf_counter() - start)
    finally:
        p.disconnect(client)


def bridge_rtf(sim_seconds: float) -> float:
    """The bridge alone, in this process, on a private port, every default publisher on."""
    url = os.environ.get("LCM_DEFAULT_URL") or f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    with Bus("bench-sim", url) as bus:
        bridge = SimBridge(bus)
        try:
            start = time.perf_counter()
            bridge.run(threading.Event(), rtf=None, duration_s=sim_seconds)
            return sim_seconds / (time.perf_counter() - start)
        finally:
            bridge.close()


def run(n: int | None = None, quiet: bool = False) -> dict:
    sim_seconds = float(n) if n else DEFAULT_SIM_SECONDS
    url = os.environ.get("LCM_DEFAULT_URL") or f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    raw = _raw_rtf(sim_seconds)
    with Bus("bench-sim", url) as bus:
        bridge = SimBridge(bus)
        try:
            start = time.perf_counter()
            bridge.run(threading.Event(), rtf=None, duration_s=sim_seconds)
            wall = time.perf_counter() - start
            bridge_rtf = sim_seconds / wall
            spent = {part: seconds * 1e3 / sim_seconds for part, seconds in bridge.wall_s.items()}
            timings = {}
            for camera_name, key in (("head_rgbd", "rgbd_640_ms"), ("head_hires", "hires_ms")):
                samples, sizes = [], []
                for _ in range(SNAPSHOTS):
                    t0 = time.perf_counter()
                    shot = bridge.snapshot(camera_name, with_depth=camera_name == "head_rgbd")
                    samples.append((time.perf_counter() - t0) * 1e3)
                    sizes.append(shot.rgb.size + (shot.depth.size if shot.has_depth else 0))
                timings[key] = round(float(np.median(samples)), 1)
                timings[key.replace("_ms", "_bytes")] = int(np.median(sizes))
        finally:
            bridge.close()
    return {"benchmark": "sim", "sim_seconds": sim_seconds, "physics_hz": PHYSICS_HZ,
            "raw_pybullet_rtf": round(raw, 2), "bridge_rtf": round(bridge_rtf, 2),
            "bridge_over_raw": round(bridge_rtf / raw, 2),
            "physics_ms": round(spent["physics"], 1), "sensors_lcm_ms": round(spent["sensors"], 1),
            "tick_ms": round(wall * 1e3 / sim_seconds - spent["physics"] - spent["sensors"], 1), **timings,
            "target_bridge_ge_0_8_raw": bridge_rtf >= 0.8 * raw, "target_bridge_ge_5x": bridge_rtf >= 5.0}
