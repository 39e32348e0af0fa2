"""Servo loops of the arms, torso and head, run at physics rate like the PR2's realtime loop.

Each joint tracks a position target (with a velocity feed-forward) under a maximum effort,
so a contact motion pushes with bounded force and never explodes. The PR2's arms carry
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
        self._dirty = True  # PyBullet motors keep their last command: resend only on change
        self._halted = False
        self._links = counterbalanced_links
        self._weights = [GRAVITY * p.getDynamicsInfo(body, link, physicsClientId=client)[0]
                         for link in counterbalanced_links]

    def positions(self) -> np.ndarray:
        states = p.getJointStates(self.body, self._indices, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def command(self, names: list[str], positions: list[float], velocities: list[float],
                max_efforts: list[float]) -> list[str]:
        """Sets targets (clamped to the joint's limits and effort); returns names it does not own."""
        unknown = []
        for k, name in enumerate(names):
            i = self.by_name.get(name)
            if i is None:
                unknown.append(name)
                continue
            joint = self.joints[i]
            target = positions[k]
            if not joint.continuous:
                target = min(max(target, joint.lower), joint.upper)
            self.targets[i] = target
            self.velocities[i] = float(np.clip(velocities[k] if k < len(velocities) else 0.0,
                                               -joint.max_velocity, joint.max_velocity))
            effort = max_efforts[k] if k < len(max_efforts) and max_efforts[k] > 0 else joint.max_effort
            self.efforts[i] = min(effort, joint.max_effort)
            self._dirty = True
        return unknown

    def hold(self) -> None:
        """Run-stop: every joint holds where it is now, at rest."""
        self.targets = self.positions()
        self.velocities[:] = 0.0
        self._dirty = True

    def step(self, halted: bool) -> None:
        if self._dirty or halted != self._halted:
            self._send(halted)
        if self._links:
            states = p.getLinkStates(self.body, self._links, physicsClientId=self.client)
            for link, weight, state in zip(self._links, self._weights, states):
                p.applyExternalForce(self.body, link, [0.0, 0.0, weight], state[0], p.WORLD_FRAME,
                                     physicsClientId=self.client)

    def _send(self, halted: bool) -> None:
        """Motor targets to PyBullet, which runs the loops at every physics step.

        One call per joint: only setJointMotorControl2 takes a velocity limit.
        """
        self._dirty, self._halted = False, halted
        for i, joint in enumerate(self.joints):
            p.setJointMotorControl2(self.body, joint.index, p.POSITION_CONTROL,
                                    targetPosition=float(self.targets[i]),
                                    targetVelocity=0.0 if halted else float(self.velocities[i]),
                                    force=float(self.efforts[i]), positionGain=POSITION_GAIN,
                                    velocityGain=VELOCITY_GAIN, maxVelocity=joint.max_velocity,
                                    physicsClientId=self.client)
