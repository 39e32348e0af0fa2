"""The PR2 grippers: gap commands with a maximum effort, and their sensors.

Fingertip pressure comes from the contact forces on each fingertip, spread over the 22
cells of the layout in docs/pr2.md §Fingertip pressure, on top of a per-cell baseline and noise (a real array never
reads zero). The accelerometer measures the palm's proper acceleration (gravity included)
in the palm frame, so a bump or a tug shows in it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

FINGER_TRAVEL_M = 0.045          # per finger; gap = sum, 0 .. 0.09 m
DEFAULT_EFFORT_N = 50.0
MAX_EFFORT_N = 100.0
# An object handed to the gripper at start (`hand_over`): held between the open fingers, then
# closed on after a while, then let go of.
HAND_OVER_CLOSE_S = 3.0
HAND_OVER_LET_GO_S = 1.0          # at the latest this long after the close starts
HAND_OVER_EFFORT_N = 40.0
HAND_OVER_HOLD_N = 50.0
FINGER_COUPLING_N = 500.0         # the linkage between the two fingers (q_l = q_r)
STALL_SPEED_MPS = 0.002
STALL_ERROR_M = 0.002
STALL_AFTER_S = 0.15
CELL_SPREAD_M = 0.004            # a contact loads the cells within a few mm of it
PRESSURE_NOISE_N = 0.02
BASELINE_MAX_N = 0.3
ACCEL_NOISE_MPS2 = 0.05
GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass
class GripperLinks:
    side: str
    finger_joints: tuple[int, int]       # l, r finger joint indices
    fingertips: tuple[int, int]          # l, r fingertip link indices
    palm: int                            # accelerometer link index


@dataclass
class Gripper:
    """One gripper's command, finger servo, and sensor models."""

    client: int
    body: int
    links: GripperLinks
    cells: tuple[np.ndarray, np.ndarray]  # (22, 3) cell centres in each fingertip's link frame
    rng: np.random.Generator
    target_gap: float = 0.09
    effort: float = DEFAULT_EFFORT_N
    stalled: bool = False
    _stall_time: float = 0.0
    _baseline: np.ndarray = field(default=None)
    _last_velocity: np.ndarray | None = None
    _dirty: bool = True  # PyBullet motors keep their last command: resend only on change
    _hand_over: tuple[int, float, float] | None = None   # constraint, close at (sim s), effort
    acceleration: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 9.81]))

    def __post_init__(self) -> None:
        self._baseline = self.rng.uniform(0.0, BASELINE_MAX_N, size=(2, len(self.cells[0])))
        # The real PR2's fingers are one linkage: they close together, symmetric about the palm,
        # so an object in the grip cannot be shoved off-centre with both fingers. Modelled as a
        # gear between the two finger joints while the gripper closes or holds; an open gripper's
        # fingers stay independent (the coupled fingers absorb a tap on a wall that the
        # accelerometer must feel as a bump).
        left, right = self.links.finger_joints
        self._coupling = p.createConstraint(self.body, left, self.body, right, p.JOINT_GEAR, [0, 1, 0], [0, 0, 0],
                                            [0, 0, 0], physicsClientId=self.client)
        p.changeConstraint(self._coupling, gearRatio=-1, maxForce=0.0, physicsClientId=self.client)
        self._coupled = False

    def command(self, gap: float, max_effort: float) -> None:
        self.target_gap = float(np.clip(gap, 0.0, 2 * FINGER_TRAVEL_M))
        self.effort = float(np.clip(max_effort if max_effort > 0 else DEFAULT_EFFORT_N, 0.0, MAX_EFFORT_N))
        self._dirty = True
        coupled = self.target_gap < self.gap() - STALL_ERROR_M   # closing (on something, maybe)
        if coupled != self._coupled:
            self._coupled = coupled
            p.changeConstraint(self._coupling, gearRatio=-1, maxForce=FINGER_COUPLING_N if coupled else 0.0,
                               physicsClientId=self.client)

    def hand_over(self, body: int, tool_link: int, now: float, close_after_s: float = HAND_OVER_CLOSE_S,
                  effort: float = HAND_OVER_EFFORT_N) -> None:
        """Someone puts a free body between the open fingertips (centred on the tool frame, aligned
        with it) and holds it there; the gripper closes on it `close_after_s` later, and they let
        go once it grips (`update_hand_over`). The fingertips are empty until then, the way a
        gripper sensor's baseline is learnt."""
        c = self.client
        for joint in self.links.finger_joints:
            p.resetJointState(self.body, joint, FINGER_TRAVEL_M, physicsClientId=c)
        self.command(2 * FINGER_TRAVEL_M, effort)
        state = p.getLinkState(self.body, tool_link, computeForwardKinematics=1, physicsClientId=c)
        xyz, quat = state[4], state[5]
        p.resetBasePositionAndOrientation(body, xyz, quat, physicsClientId=c)
        p.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=c)
        # The hand holding it, fixed to the tool link (constraint frames are in its inertial frame).
        inv_xyz, inv_quat = p.invertTransform(state[0], state[1])
        rel_xyz, rel_quat = p.multiplyTransforms(inv_xyz, inv_quat, xyz, quat)
        constraint = p.createConstraint(self.body, tool_link, body, -1, p.JOINT_FIXED, [0, 0, 0], rel_xyz,
                                        [0, 0, 0], parentFrameOrientation=rel_quat, physicsClientId=c)
        p.changeConstraint(constraint, maxForce=HAND_OVER_HOLD_N, physicsClientId=c)
        self._hand_over = (constraint, now + close_after_s, effort)

    def update_hand_over(self, now: float) -> None:
        """Closes on a handed-over object when due; the person lets go once it stalls on it."""
        if self._hand_over is None:
            return
        constraint, close_at, effort = self._hand_over
        if now < close_at:
            return
        if self.target_gap > 0.0:
            self.command(0.0, effort)
        elif self.stalled or now >= close_at + HAND_OVER_LET_GO_S:
            p.removeConstraint(constraint, physicsClientId=self.client)
            self._hand_over = None

    def hold(self) -> None:
        self.target_gap = self.gap()
        self._dirty = True

    def finger_states(self) -> list[tuple]:
        return p.getJointStates(self.body, list(self.links.finger_joints), physicsClientId=self.client)

    def gap(self) -> float:
        return float(sum(s[0] for s in self.finger_states()))

    def applied_effort(self) -> float:
        return float(max(abs(s[3]) for s in self.finger_states()))

    def step(self) -> None:
        """Finger servo: each finger half the gap, with bounded force (PyBullet runs the loop)."""
        if self._dirty:
            self._dirty = False
            half = self.target_gap / 2
            p.setJointMotorControlArray(self.body, list(self.links.finger_joints), p.POSITION_CONTROL,
                                        targetPositions=[half, half], forces=[self.effort, self.effort],
                                        positionGains=[0.3, 0.3], physicsClientId=self.client)

    def sense(self, dt: float) -> None:
        """Stall detection and the accelerometer, sampled every `dt` s of sim time."""
        states = self.finger_states()
        error = abs(sum(s[0] for s in states) - self.target_gap)
        moving = max(abs(s[1]) for s in states) > STALL_SPEED_MPS
        self._stall_time = self._stall_time + dt if (error > STALL_ERROR_M and not moving) else 0.0
        self.stalled = self._stall_time >= STALL_AFTER_S
        state = p.getLinkState(self.body, self.links.palm, computeLinkVelocity=1,
                               physicsClientId=self.client)
        velocity = np.array(state[6])
        if self._last_velocity is not None:
            world_accel = (velocity - self._last_velocity) / dt - GRAVITY
            rotation = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            self.acceleration = rotation.T @ world_accel
        self._last_velocity = velocity

    def measured_acceleration(self) -> np.ndarray:
        return self.acceleration + self.rng.normal(0, ACCEL_NOISE_MPS2, 3)

    def pressures(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-cell force (N) on the l and r fingertips, baseline and noise included."""
        out = []
        for k, (tip, cells) in enumerate(zip(self.links.fingertips, self.cells)):
            forces = np.zeros(len(cells))
            state = p.getLinkState(self.body, tip, physicsClientId=self.client)
            inv_pos, inv_quat = p.invertTransform(state[4], state[5])
            for contact in p.getContactPoints(bodyA=self.body, linkIndexA=tip, physicsClientId=self.client):
                local, _ = p.multiplyTransforms(inv_pos, inv_quat, contact[5], [0, 0, 0, 1])
                d2 = np.sum((cells - np.array(local)) ** 2, axis=1)
                weights = np.exp(-d2 / (2 * CELL_SPREAD_M ** 2))
                if weights.sum() > 1e-6:
                    forces += contact[9] * weights / weights.sum()
            out.append(forces + self._baseline[k] + self.rng.normal(0, PRESSURE_NOISE_N, len(forces)))
        return out[0], out[1]

    def held_body(self, graspable: dict[int, str]) -> str:
        """The graspable body both fingertips touch, if any (ground truth)."""
        touched = []
        for tip in self.links.fingertips:
            bodies = {c[2] for c in p.getContactPoints(bodyA=self.body, linkIndexA=tip,
                                                        physicsClientId=self.client)}
            touched.append(bodies)
        both = touched[0] & touched[1]
        return next((graspable[b] for b in both if b in graspable), "")
