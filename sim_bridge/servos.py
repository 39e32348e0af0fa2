"""Servo loops of the arms, torso and head, run at physics rate like the PR2's realtime loop.

Each joint tracks a position target (with a velocity feed-forward) under a maximum effort,
so a contact motion pushes with bounded force and never explodes. Between two commands the
target moves on along the commanded velocity, from the command's stamp (for at most
STREAM_HORIZON_S), as the PR2's realtime trajectory controller samples its spline at 1 kHz: a
target held still for a command period while the feed-forward says "move" makes the joint
surge and brake at the command rate, a vibration the palm's accelerometer would feel as a
10-30 m/s^2 shake in every motion. The PR2's arms carry
counterbalance springs; here every arm and head link gets the force that cancels its weight,
so the effort budget goes to motion and contact, as on the robot.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

GRAVITY = 9.81
POSITION_GAIN = 0.5
VELOCITY_GAIN = 1.0
STREAM_HORIZON_S = 0.1    # ten command periods: a stream that stops longer than this is held


@dataclass(frozen=True)
class ServoJoint:
    name: str
    index: int
    lower: float
    upper: float
    max_velocity: float
    max_effort: float
    continuous: bool


class JointServos:
    """Position targets with bounded effort for a set of joints of one body."""

    def __init__(self, client: int, body: int, joints: list[ServoJoint], counterbalanced_links: list[int]) -> None:
        self.client, self.body = client, body
        self.joints = joints
        self.by_name = {j.name: i for i, j in enumerate(joints)}
        self._indices = [j.index for j in joints]
        self.targets = self.positions()
        self.velocities = np.zeros(len(joints))
        self.efforts = np.array([j.max_effort for j in joints])
        self._streaming = np.zeros(len(joints), dtype=bool)   # target moving along its velocity
        self._stream_left = np.zeros(len(joints))             # s it may go on moving
        self._dirty = True  # PyBullet motors keep their last command: resend only on change
        self._halted = False
        self._links = counterbalanced_links
        self._weights = [GRAVITY * p.getDynamicsInfo(body, link, physicsClientId=client)[0]
                         for link in counterbalanced_links]

    def positions(self) -> np.ndarray:
        states = p.getJointStates(self.body, self._indices, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def command(self, names: list[str], positions: list[float], velocities: list[float],
                max_efforts: list[float], age: float = 0.0) -> list[str]:
        """Sets targets (clamped to the joint's limits and effort); returns names it does not own.

        age: how long ago (s) the command was stamped; a moving target is put where its
        velocity has taken it since.
        """
        age = min(max(age, 0.0), STREAM_HORIZON_S)
        unknown = []
        for k, name in enumerate(names):
            i = self.by_name.get(name)
            if i is None:
                unknown.append(name)
                continue
            joint = self.joints[i]
            self.velocities[i] = float(np.clip(velocities[k] if k < len(velocities) else 0.0,
                                               -joint.max_velocity, joint.max_velocity))
            self.targets[i] = self._clamped(joint, positions[k] + self.velocities[i] * age)
            self._streaming[i] = self.velocities[i] != 0.0
            self._stream_left[i] = STREAM_HORIZON_S - age
            effort = max_efforts[k] if k < len(max_efforts) and max_efforts[k] > 0 else joint.max_effort
            self.efforts[i] = min(effort, joint.max_effort)
            self._dirty = True
        return unknown

    def hold(self) -> None:
        """Run-stop: every joint holds where it is now, at rest."""
        self.targets = self.positions()
        self.velocities[:] = 0.0
        self._streaming[:] = False
        self._dirty = True

    def step(self, halted: bool, dt: float) -> None:
        if self._dirty or halted != self._halted:
            self._send(halted)
        elif not halted and self._streaming.any():
            self._advance(dt)
        if self._links:
            states = p.getLinkStates(self.body, self._links, physicsClientId=self.client)
            for link, weight, state in zip(self._links, self._weights, states):
                p.applyExternalForce(self.body, link, [0.0, 0.0, weight], state[0], p.WORLD_FRAME,
                                     physicsClientId=self.client)

    def _advance(self, dt: float) -> None:
        """Moving targets go on along their velocity; past the horizon they stop there."""
        for i in np.flatnonzero(self._streaming):
            self._stream_left[i] -= dt
            if self._stream_left[i] < 0.0:
                self._streaming[i], self.velocities[i] = False, 0.0
            else:
                self.targets[i] = self._clamped(self.joints[i], self.targets[i] + self.velocities[i] * dt)
            self._send_joint(i, halted=False)

    @staticmethod
    def _clamped(joint: ServoJoint, target: float) -> float:
        return target if joint.continuous else min(max(target, joint.lower), joint.upper)

    def _send(self, halted: bool) -> None:
        """Motor targets to PyBullet, which runs the loops at every physics step.

        One call per joint: only setJointMotorControl2 takes a velocity limit.
        """
        self._dirty, self._halted = False, halted
        for i in range(len(self.joints)):
            self._send_joint(i, halted)

    def _send_joint(self, i: int, halted: bool) -> None:
        joint = self.joints[i]
        p.setJointMotorControl2(self.body, joint.index, p.POSITION_CONTROL,
                                targetPosition=float(self.targets[i]),
                                targetVelocity=0.0 if halted else float(self.velocities[i]),
                                force=float(self.efforts[i]), positionGain=POSITION_GAIN,
                                velocityGain=VELOCITY_GAIN, maxVelocity=joint.max_velocity,
                                physicsClientId=self.client)
