"""The PR2's holonomic base: velocity commands with limits and a watchdog, and drifting odometry.

A zero twist is a stop: the base then brakes with its wheels' full force (STOP_DECEL_MPS2)
instead of at the controller's 2 m/s² comfort limit, so a cancel or an abort stops it as fast as
the hardware can. (The watchdog's stop is the controller's ordinary ramp, as on the PR2.)

The simulator moves the base as a whole (x, y, yaw) through a fixed constraint to the world
whose target is advanced each physics step, with a bounded force: the base pushes against a
wall instead of passing through it, and never tips. Odometry integrates the motion the base
really made, with per-run scale errors and noise, as wheel odometry does; the true pose is
for evaluation only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

# docs/pr2.md §Base: deployed base controller limits and command timeout.
MAX_LINEAR_MPS = 1.0
MAX_ANGULAR_RPS = 2.0
LINEAR_ACCEL_MPS2 = 2.0
ANGULAR_ACCEL_RPS2 = 2.0
WATCHDOG_S = 0.2
# A commanded stop brakes with the wheels' full force, docs/pr2.md §Base: 8 driven wheels x 7 N·m
# (their effort limit) / 0.0748 m radius = 749 N, over the 263 kg of pr2_description/pr2.urdf.
# Not more: it is what the motors can do, and the PR2 (centre of mass 0.45 m up, wheels
# 0.22 m from the centre) would tip forward above about 5 m/s².
STOP_DECEL_MPS2 = 2.8
DRIVE_FORCE_N = 3000.0
# How far the driven target may lead the real base: blocked by a wall, the base pushes
# with bounded force and the target does not run away.
MAX_LEAD_M = 0.05
MAX_LEAD_RAD = 0.1

# Odometry error model: per-run scale errors and per-metre / per-radian noise.
ODOM_SCALE_SIGMA = 0.01
ODOM_YAW_SCALE_SIGMA = 0.02
ODOM_NOISE_PER_M = 0.002
ODOM_NOISE_PER_RAD = 0.004


@dataclass
class Pose2D:
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def quat(self) -> tuple[float, float, float, float]:
        return tuple(p.getQuaternionFromEuler([0.0, 0.0, self.yaw]))


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class HolonomicBase:
    """Drives `body` like the PR2 base controller; keeps odometry and the true pose apart."""

    def __init__(self, client: int, body: int, start: Pose2D, rng: np.random.Generator) -> None:
        self.client, self.body, self._rng = client, body, rng
        self._constraint = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                              [start.x, start.y, 0.0], childFrameOrientation=start.quat(),
                                              physicsClientId=client)
        p.changeConstraint(self._constraint, maxForce=DRIVE_FORCE_N, physicsClientId=client)
        self._command = np.zeros(3)      # vx, vy (base frame), wz as last commanded
        self._command_time = -math.inf
        self.velocity = np.zeros(3)      # what the controller currently drives (after limits)
        self._scale = np.array([1 + rng.normal(0, ODOM_SCALE_SIGMA), 1 + rng.normal(0, ODOM_SCALE_SIGMA),
                                1 + rng.normal(0, ODOM_YAW_SCALE_SIGMA)])
        self.odom = Pose2D()
        self._target = start
        self._parked = False
        self._last_true = self.true_pose()

    def true_pose(self) -> Pose2D:
        """EVALUATION ONLY: where the base really is."""
        (x, y, _), quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return Pose2D(x, y, p.getEulerFromQuaternion(quat)[2])

    def command(self, vx: float, vy: float, wz: float, sim_time: float) -> None:
        self._command = np.array([vx, vy, wz], dtype=float)
        self._command_time = sim_time

    def teleport(self, pose: Pose2D, restart_odometry: bool = True) -> None:
        """Experiments and `rosco sim place`: the base is put at `pose`. Odometry starts again
        from zero (a new start), or runs on where it was (the robot was carried: its wheels
        saw nothing, so only the localizer can tell, from an initial pose and the laser)."""
        p.resetBasePositionAndOrientation(self.body, [pose.x, pose.y, 0.0], pose.quat(),
                                          physicsClientId=self.client)
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        p.changeConstraint(self._constraint, jointChildPivot=[pose.x, pose.y, 0.0],
                           jointChildFrameOrientation=pose.quat(), maxForce=DRIVE_FORCE_N,
                           physicsClientId=self.client)
        self.velocity[:] = 0.0
        self._command[:] = 0.0
        if restart_odometry:
            self.odom = Pose2D()
        self._target = self._last_true = pose
        self._parked = False

    def step(self, dt: float, sim_time: float, halted: bool) -> None:
        """One physics step: watchdog, velocity and acceleration limits, then drive."""
        fresh = sim_time - self._command_time <= WATCHDOG_S
        wanted = self._command if fresh and not halted else np.zeros(3)
        linear = wanted[:2]
        speed = float(np.hypot(*linear))
        if speed > MAX_LINEAR_MPS:
            linear = linear * (MAX_LINEAR_MPS / speed)
        wanted = np.array([linear[0], linear[1], np.clip(wanted[2], -MAX_ANGULAR_RPS, MAX_ANGULAR_RPS)])
        if halted:
            self.velocity[:] = 0.0  # the run-stop stops the base within this tick
        else:
            # The linear limit bounds the change of the velocity vector (not each axis: a diagonal
            # motion would brake at sqrt(2) times it).
            linear_accel = STOP_DECEL_MPS2 if fresh and not self._command.any() else LINEAR_ACCEL_MPS2
            change = wanted - self.velocity
            norm = float(np.hypot(*change[:2]))
            if norm > linear_accel * dt:
                change[:2] *= linear_accel * dt / norm
            change[2] = np.clip(change[2], -ANGULAR_ACCEL_RPS2 * dt, ANGULAR_ACCEL_RPS2 * dt)
            self.velocity += change
        if not self.velocity.any() and self._parked:
            return  # at rest and the constraint already holds it where it is
        self._parked = not self.velocity.any()
        target, pose = self._target, self.true_pose()
        c, s = math.cos(target.yaw), math.sin(target.yaw)
        vx, vy, wz = self.velocity
        x, y = target.x + (c * vx - s * vy) * dt, target.y + (s * vx + c * vy) * dt
        lead = math.hypot(x - pose.x, y - pose.y)
        if lead > MAX_LEAD_M:
            x, y = pose.x + (x - pose.x) * MAX_LEAD_M / lead, pose.y + (y - pose.y) * MAX_LEAD_M / lead
        yaw_lead = float(np.clip(_wrap(target.yaw + wz * dt - pose.yaw), -MAX_LEAD_RAD, MAX_LEAD_RAD))
        target = self._target = Pose2D(x, y, pose.yaw + yaw_lead)
        p.changeConstraint(self._constraint, jointChildPivot=[target.x, target.y, 0.0],
                           jointChildFrameOrientation=target.quat(), maxForce=DRIVE_FORCE_N,
                           physicsClientId=self.client)

    def update_odometry(self) -> Pose2D:
        """Integrates the true motion since the last call, with wheel-like errors."""
        now = self.true_pose()
        last = self._last_true
        c, s = math.cos(last.yaw), math.sin(last.yaw)
        dx_w, dy_w = now.x - last.x, now.y - last.y
        local = np.array([c * dx_w + s * dy_w, -s * dx_w + c * dy_w, _wrap(now.yaw - last.yaw)])
        self._last_true = now
        distance, turn = float(np.hypot(local[0], local[1])), abs(local[2])
        noisy = local * self._scale
        noisy[:2] += self._rng.normal(0, ODOM_NOISE_PER_M * math.sqrt(distance) + 1e-9, 2)
        noisy[2] += self._rng.normal(0, ODOM_NOISE_PER_RAD * math.sqrt(turn) + 1e-9)
        o = self.odom
        co, so = math.cos(o.yaw), math.sin(o.yaw)
        self.odom = Pose2D(o.x + co * noisy[0] - so * noisy[1], o.y + so * noisy[0] + co * noisy[1],
                           _wrap(o.yaw + noisy[2]))
        return self.odom

    @property
    def odom_velocity(self) -> np.ndarray:
        return self.velocity * self._scale
