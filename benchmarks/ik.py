"""How well the arm's IK (pink on the Pinocchio model, services/arm/kinematics.py) reaches.

In-process, no set: the solver alone, as the arm service calls it.

- ik_success, ik_ms_p50, ik_ms_p95: for each arm with the torso, n random joint configurations
  within the limits (seed SEED); the tool frame's pose of each, by forward kinematics, is the
  target, so every target is reachable. The solve starts from the untucked arm at mid torso,
  as a goal after `tuck` would, then from random starts (`SOLVE_STARTS`), and counts when the
  pose is within SOLVED_M and SOLVED_RAD with every joint inside its limits.
- wall_pose_success: level, wall-facing gripper poses (the tool's x axis straight ahead, as
  for a light switch) at heights 0.8 to 1.5 m, 0.5 to 0.7 m ahead of the base, in front of
  each shoulder.
"""
from __future__ import annotations

import sys
import time

import numpy as np
import pinocchio as pin

from pr2_description import ARM_JOINTS, SIDES, TORSO_JOINT, TUCK_PRESETS, joint_limits
from services.arm.kinematics import SOLVE_STARTS, SOLVED_M, SOLVED_RAD, IkChain, Kinematics

DEFAULT_N = 500
SEED = 13
WALL_HEIGHTS_M = np.round(np.arange(0.8, 1.501, 0.1), 2)
WALL_AHEAD_M = (0.5, 0.6, 0.7)
SHOULDER_Y_M = {"left": 0.188, "right": -0.188}   # docs/pr2.md: the shoulder pan joints' y
TARGETS = {"ik_success": 0.99, "ik_ms_p50": 5.0, "wall_pose_success": 1.0}


def _others(side: str) -> dict[str, float]:
    """The other arm tucked (it does not move this arm's tool frame; the model needs a value)."""
    other = "left" if side == "right" else "right"
    return dict(TUCK_PRESETS[f"{other[0]}_arm_tucked"])


def _seed(side: str) -> np.ndarray:
    torso = joint_limits()[TORSO_JOINT]
    untucked = TUCK_PRESETS[f"{side[0]}_arm_untucked"]
    return np.array([untucked[name] for name in ARM_JOINTS[side]] + [(torso.lower + torso.upper) / 2])


def _solve(chain: IkChain, target: pin.SE3, seed: np.ndarray, rng_seed: int) -> tuple[bool, float]:
    """(solved within tolerance and limits, wall ms)."""
    started = time.perf_counter()
    found = chain.solve(target, chain.random_starts(seed, SOLVE_STARTS, rng_seed), lambda _k, n: n > 0)
    ms = (time.perf_counter() - started) * 1e3
    if not found:
        return False, ms
    theta = found[0]
    error = pin.log6(chain.tool_pose(theta).actInv(target)).vector
    inside = bool(np.all(theta >= chain.lower - 1e-9) and np.all(theta <= chain.upper + 1e-9))
    return bool(inside and np.linalg.norm(error[:3]) <= SOLVED_M and np.linalg.norm(error[3:]) <= SOLVED_RAD), ms


def run(n: int | None = None, quiet: bool = False) -> dict:
    n = n or DEFAULT_N
    kin = Kinematics()
    rng = np.random.default_rng(SEED)
    random_ok, times, wall_ok, wall_total, failed_walls = 0, [], 0, 0, []
    for side in SIDES:
        chain = IkChain(kin, side, _others(side), torso_free=True)
        seed = _seed(side)
        lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
        upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
        for k in range(n):
            target = chain.tool_pose(rng.uniform(lower, upper))
            ok, ms = _solve(chain, target, seed, k)
            random_ok += ok
            times.append(ms)
        for z in WALL_HEIGHTS_M:
            for x in WALL_AHEAD_M:
                target = pin.SE3(np.eye(3), np.array([x, SHOULDER_Y_M[side], z]))
                ok, _ = _solve(chain, target, seed, 0)
                wall_ok += ok
                wall_total += 1
                if not ok:
                    failed_walls.append([side, float(x), float(z)])
        if not quiet:
            print(f"{side}: {random_ok}/{n * (SIDES.index(side) + 1)} random poses so far", file=sys.stderr)
    result = {
        "benchmark": "ik", "seed": SEED, "samples_per_arm": n, "solver": "pink (daqp), multi-start",
        "ik_success": round(random_ok / (n * len(SIDES)), 4),
        "ik_ms_p50": round(float(np.percentile(times, 50)), 2),
        "ik_ms_p95": round(float(np.percentile(times, 95)), 2),
        "wall_pose_success": round(wall_ok / wall_total, 4), "wall_poses": wall_total,
        "wall_poses_failed": failed_walls,
    }
    result["targets"] = {"ik_success_ge_0_99": result["ik_success"] >= TARGETS["ik_success"],
                         "ik_ms_p50_le_5": result["ik_ms_p50"] <= TARGETS["ik_ms_p50"],
                         "wall_pose_success_1": result["wall_pose_success"] >= TARGETS["wall_pose_success"]}
    return result
