"""Pinocchio kinematics of the simulator's own URDF: tool poses, frame Jacobians, IK steps.

The model is fixed-base with its root at `base_footprint`, so every pose here is in that
frame. Joint values are always handled as plain angles by name (continuous joints too, which
Pinocchio stores as (cos, sin)): commands stay in the same multi-turn representation as the
joint states, so a wrist at 7 rad is never told to unwind to 0.7 rad.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

import pr2_description
from pr2_description import ARM_JOINTS, JointLimits, joint_limits

LIMIT_MARGIN_RAD = 0.01     # IK keeps this far inside the hard limits
SOLVE_STARTS = 8            # ArmIk.solve: the setpoint, then random configurations (fixed seed)
SOLVED_M, SOLVED_RAD = 0.001, 0.01
ORIENTATION_WEIGHT_M = 0.2  # ArmIk.solve: metres of position error worth one radian of rotation


@dataclass(frozen=True)
class IkGains:
    """Resolved-rate IK: pose error gain, speed caps, damping and the nullspace posture pull."""

    pose_gain: float = 10.0          # 1/s: fraction of the pose error corrected per second
    max_linear_speed: float = 0.5    # m/s of the tool setpoint
    max_angular_speed: float = 2.0   # rad/s
    singular_threshold: float = 0.05  # smallest singular value below which damping starts
    max_damping: float = 0.08
    posture_gain: float = 1.0        # 1/s towards the posture in the Jacobian's nullspace


class Kinematics:
    """Forward kinematics and Jacobians on pr2.urdf; one instance is shared, `Data` is per goal."""

    def __init__(self) -> None:
        self.model = pr2_description.model()
        self.limits: dict[str, JointLimits] = joint_limits()
        self._q_slot: dict[str, tuple[int, int]] = {}
        self._v_index: dict[str, int] = {}
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            self._q_slot[self.model.names[j]] = (joint.idx_q, joint.nq)
            self._v_index[self.model.names[j]] = joint.idx_v

    def new_data(self) -> pin.Data:
        return self.model.createData()

    def has_frame(self, frame: str) -> bool:
        return self.model.existFrame(frame)

    def configuration(self, positions: Mapping[str, float]) -> np.ndarray:
        """Pinocchio's q from joint angles by name; unnamed joints at zero."""
        q = pin.neutral(self.model)
        for name, value in positions.items():
            slot = self._q_slot.get(name)
            if slot is None:
                continue
            start, nq = slot
            if nq == 2:
                q[start:start + 2] = np.cos(value), np.sin(value)
            else:
                q[start] = value
        return q

    def frame_pose(self, data: pin.Data, q: np.ndarray, frame: str) -> pin.SE3:
        """Pose of `frame` in base_footprint."""
        frame_id = self.model.getFrameId(frame)
        pin.forwardKinematics(self.model, data, q)
        return pin.updateFramePlacement(self.model, data, frame_id).copy()

    def jacobian(self, data: pin.Data, q: np.ndarray, frame: str, joints: list[str]) -> np.ndarray:
        """(6, len(joints)): the frame origin's linear and angular velocity in base axes."""
        frame_id = self.model.getFrameId(frame)
        full = pin.computeFrameJacobian(self.model, data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)
        return full[:, [self._v_index[name] for name in joints]]

    def moves_with(self, frame: str, joints: list[str]) -> bool:
        """True when any of `joints` moves `frame` (e.g. a gripper frame and its arm)."""
        if not self.has_frame(frame):
            return False
        joint_id = self.model.frames[self.model.getFrameId(frame)].parentJoint
        ids = {self.model.getJointId(name) for name in joints}
        return any(j in ids for j in self.model.supports[joint_id])


def pose_error(current: pin.SE3, target: pin.SE3) -> np.ndarray:
    """(6,): target - current as a translation and a rotation vector, in base axes."""
    rotation = pin.log3(target.rotation @ current.rotation.T)
    return np.concatenate([target.translation - current.translation, rotation])


def damped_pinv(jacobian: np.ndarray, gains: IkGains) -> np.ndarray:
    """Damped least squares with damping only near singularities (Maciejewski & Klein)."""
    u, sigma, vt = np.linalg.svd(jacobian, full_matrices=False)
    smallest = sigma[-1]
    damping2 = 0.0
    if smallest < gains.singular_threshold:
        damping2 = (1.0 - (smallest / gains.singular_threshold) ** 2) * gains.max_damping ** 2
    return vt.T @ np.diag(sigma / (sigma ** 2 + damping2)) @ u.T


class ArmIk:
    """Differential IK of one arm: a joint setpoint that follows a moving tool pose.

    The setpoint `theta` lives on the model (it is integrated, not read back from the
    sensors), so in free space it is exactly on the Cartesian path and the servos track it;
    `limit_lead` keeps it within reach of the measured arm when something blocks the arm, so
    the push stays bounded by the servo's effort. The seventh degree of freedom is resolved by
    pulling towards `posture` in the Jacobian's nullspace.
    """

    def __init__(self, kin: Kinematics, side: str, theta: np.ndarray, posture: np.ndarray | None = None,
                 gains: IkGains = IkGains()) -> None:
        self.kin, self.side, self.gains = kin, side, gains
        self.joints = ARM_JOINTS[side]
        self.tool = f"{side[0]}_gripper_tool_frame"
        self.data = kin.new_data()
        self.theta = np.array(theta, dtype=float)
        self.posture = self.theta.copy() if posture is None else np.array(posture, dtype=float)
        limits = [kin.limits[name] for name in self.joints]
        self._lower = np.array([lim.lower + LIMIT_MARGIN_RAD for lim in limits])
        self._upper = np.array([lim.upper - LIMIT_MARGIN_RAD for lim in limits])
        self._max_velocity = np.array([lim.velocity for lim in limits])

    def _q(self, others: Mapping[str, float], theta: np.ndarray) -> np.ndarray:
        return self.kin.configuration({**others, **dict(zip(self.joints, theta))})

    def tool_pose(self, others: Mapping[str, float], theta: np.ndarray | None = None) -> pin.SE3:
        theta = self.theta if theta is None else theta
        return self.kin.frame_pose(self.data, self._q(others, theta), self.tool)

    def step(self, others: Mapping[str, float], target: pin.SE3, twist: np.ndarray, dt: float) -> np.ndarray:
        """Moves the setpoint one period towards `target` (with feed-forward `twist`); returns dθ/dt."""
        q = self._q(others, self.theta)
        error = pose_error(self.kin.frame_pose(self.data, q, self.tool), target)
        command = twist + self.gains.pose_gain * error
        command[:3] = _capped(command[:3], self.gains.max_linear_speed)
        command[3:] = _capped(command[3:], self.gains.max_angular_speed)
        jac = self.kin.jacobian(self.data, q, self.tool, self.joints)
        pinv = damped_pinv(jac, self.gains)
        nullspace = np.eye(len(self.joints)) - pinv @ jac
        velocity = pinv @ command + nullspace @ (self.gains.posture_gain * (self.posture - self.theta))
        worst = np.max(np.abs(velocity) / (0.9 * self._max_velocity))
        if worst > 1.0:
            velocity /= worst  # same direction, within every joint's velocity limit
        self.theta = np.clip(self.theta + velocity * dt, self._lower, self._upper)
        return velocity

    def solve(self, others: Mapping[str, float], target: pin.SE3) -> np.ndarray | None:
        """Joint angles within the limits that put the tool frame at `target`, nearest the setpoint.

        Resolved-rate steps only go downhill: from the untucked arm, the gripper level at
        shoulder height needs the forearm rolled by more than 2 rad past the wrist's flex
        limit, and the steps stall at that limit 60-80 degrees off. This searches from several
        starts (the setpoint first) with bounded least squares. None if no start gets there.
        """
        lower = np.where(np.isfinite(self._lower), self._lower, self.theta - np.pi)
        upper = np.where(np.isfinite(self._upper), self._upper, self.theta + np.pi)

        def residual(offset: np.ndarray) -> np.ndarray:
            error = pin.log6(self.tool_pose(others, lower + offset).actInv(target)).vector
            return np.concatenate([error[:3], ORIENTATION_WEIGHT_M * error[3:]])

        # Offsets from the lower limits: least_squares sizes its first step from the start's norm.
        rng = np.random.default_rng(0)
        starts = [np.clip(self.theta, lower, upper)] + list(rng.uniform(lower, upper, (SOLVE_STARTS - 1, len(lower))))
        solutions: list[np.ndarray] = []
        for k, start in enumerate(starts):
            theta = lower + least_squares(residual, start - lower, bounds=(0.0, upper - lower)).x
            error = pin.log6(self.tool_pose(others, theta).actInv(target)).vector
            if np.linalg.norm(error[:3]) <= SOLVED_M and np.linalg.norm(error[3:]) <= SOLVED_RAD:
                solutions.append(theta)
            if (k == 0 and solutions) or len(solutions) == 2:
                break  # the setpoint's own basin, or the nearer of two others
        return min(solutions, key=lambda theta: float(np.linalg.norm(theta - self.theta)), default=None)

    def limit_lead(self, measured: np.ndarray, lead: float) -> None:
        """Keeps the setpoint within `lead` rad of the measured joints."""
        self.theta = np.clip(self.theta, measured - lead, measured + lead)


def _capped(vector: np.ndarray, norm: float) -> np.ndarray:
    length = float(np.linalg.norm(vector))
    return vector * (norm / length) if length > norm else vector
