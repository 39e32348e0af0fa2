"""Pinocchio kinematics of the simulator's own URDF: tool poses, and IK by pink (QP steps on Pinocchio).

The model is fixed-base with its root at `base_footprint`, so every pose here is in that
frame. Joint values are always handled as plain angles by name (continuous joints too, which
Pinocchio stores as (cos, sin)): commands stay in the same multi-turn representation as the
joint states, so a wrist at 7 rad is never told to unwind to 0.7 rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
import pinocchio as pin
from pink import Configuration, solve_ik
from pink.limits import ConfigurationLimit, VelocityLimit
from pink.tasks import FrameTask, PostureTask

import pr2_description
from pr2_description import ARM_JOINTS, TORSO_JOINT, JointLimits, joint_limits

QP_SOLVER = "daqp"          # pink's QP backend (qpsolvers): a small dense active-set solver
LIMIT_MARGIN_RAD = 0.01     # IK keeps this far inside the hard limits
VELOCITY_SHARE = 0.9        # of each joint's URDF velocity limit
SOLVE_STARTS = 16           # IkChain.solve: the setpoint, then random configurations (fixed seed)
SOLVE_STEPS = 60            # QP steps per start
SOLVE_DT_S = 0.1            # the step's time: the QP closes the whole pose error in one step, within limits
SOLVE_POSTURE_COST = 1e-3   # keeps a solve near its start among the arm's redundant solutions
SOLVED_M, SOLVED_RAD = 0.001, 0.01
ORIENTATION_WEIGHT_M = 0.2  # metres of position error worth one radian of rotation
TRACK_LM_DAMPING = 1e-4     # Levenberg-Marquardt damping of the tracking step near singularities
TORSO_MOVED_M = 1e-4        # a torso that moved more than this rebuilds an arm's chain


@dataclass(frozen=True)
class IkGains:
    """Tracking IK: pose error gain, speed caps of the tool setpoint, posture pull."""

    pose_gain: float = 10.0          # 1/s: fraction of the pose error corrected per second
    max_linear_speed: float = 0.5    # m/s of the tool setpoint
    max_angular_speed: float = 2.0   # rad/s
    posture_gain: float = 1.0        # 1/s towards the posture, weighted far below the pose
    posture_cost: float = 1e-3       # the posture's weight against the tool pose's (1 per m)


class Kinematics:
    """Forward kinematics and Jacobians on pr2.urdf; one instance is shared, `Data` is per goal."""

    def __init__(self) -> None:
        self.model = pr2_description.model()
        self.limits: dict[str, JointLimits] = joint_limits()

    def new_data(self) -> pin.Data:
        return self.model.createData()

    def has_frame(self, frame: str) -> bool:
        return self.model.existFrame(frame)

    def configuration(self, positions: Mapping[str, float]) -> np.ndarray:
        """Pinocchio's q from joint angles by name; unnamed joints at zero."""
        return pr2_description.configuration(positions)[0]

    def frame_pose(self, data: pin.Data, q: np.ndarray, frame: str) -> pin.SE3:
        """Pose of `frame` in base_footprint."""
        frame_id = self.model.getFrameId(frame)
        pin.forwardKinematics(self.model, data, q)
        return pin.updateFramePlacement(self.model, data, frame_id).copy()

    def moves_with(self, frame: str, joints: list[str]) -> bool:
        """True when any of `joints` moves `frame` (e.g. a gripper frame and its arm)."""
        if not self.has_frame(frame):
            return False
        joint_id = self.model.frames[self.model.getFrameId(frame)].parentJoint
        ids = {self.model.getJointId(name) for name in joints}
        return any(j in ids for j in self.model.supports[joint_id])


def _angles_into(q: np.ndarray, slots: list[tuple[int, int]], values) -> np.ndarray:
    """Writes angles into Pinocchio's q at (idx_q, nq) slots: continuous joints (nq 2) as cos, sin."""
    for (start, nq), value in zip(slots, values):
        if nq == 2:
            q[start:start + 2] = math.cos(value), math.sin(value)
        else:
            q[start] = value
    return q


def pose_error(current: pin.SE3, target: pin.SE3) -> np.ndarray:
    """(6,): target - current as a translation and a rotation vector, in base axes."""
    rotation = pin.log3(target.rotation @ current.rotation.T)
    return np.concatenate([target.translation - current.translation, rotation])


class IkChain:
    """One arm (and the torso, if `torso_free`) as a Pinocchio model of its own, for pink.

    pink solves IK as a QP over every joint of the model it is given, so the chain is the URDF
    with every other joint locked where `others` has it (`buildReducedModel`): the torso height
    and the other arm then only place the chain, they are not moved. Joint limits are the
    URDF's, LIMIT_MARGIN_RAD inside, and velocities VELOCITY_SHARE of the URDF's.
    """

    def __init__(self, kin: Kinematics, side: str, others: Mapping[str, float], torso_free: bool = False) -> None:
        self.joints = ARM_JOINTS[side] + ([TORSO_JOINT] if torso_free else [])
        self.tool = f"{side[0]}_gripper_tool_frame"
        full = kin.model
        keep = {full.getJointId(name) for name in self.joints}
        locked = [j for j in range(1, full.njoints) if j not in keep]
        self.model = pin.buildReducedModel(full, locked, kin.configuration(others))
        self._slots = []
        for name in self.joints:
            joint = self.model.joints[self.model.getJointId(name)]
            self._slots.append((joint.idx_q, joint.nq, joint.idx_v))
        bounded = [start for start, nq, _ in self._slots if nq == 1]   # not the (cos, sin) of continuous joints
        self.model.lowerPositionLimit[bounded] += LIMIT_MARGIN_RAD
        self.model.upperPositionLimit[bounded] -= LIMIT_MARGIN_RAD
        self.model.velocityLimit = VELOCITY_SHARE * self.model.velocityLimit
        self.data = self.model.createData()
        self.lower = np.array([self.model.lowerPositionLimit[start] if nq == 1 else -np.inf
                               for start, nq, _ in self._slots])
        self.upper = np.array([self.model.upperPositionLimit[start] if nq == 1 else np.inf
                               for start, nq, _ in self._slots])
        self.position_limit = ConfigurationLimit(self.model)
        self.velocity_limit = VelocityLimit(self.model)

    def q(self, theta: np.ndarray) -> np.ndarray:
        """pink's configuration from angles in `joints` order (continuous joints as cos, sin)."""
        return _angles_into(np.empty(self.model.nq), [(start, nq) for start, nq, _ in self._slots], theta)

    def velocity(self, v: np.ndarray) -> np.ndarray:
        """A tangent vector of the chain as joint velocities in `joints` order."""
        return np.array([v[idx_v] for _, _, idx_v in self._slots])

    def angles(self, q: np.ndarray, near: np.ndarray) -> np.ndarray:
        """Angles of configuration q; continuous joints the turn nearest `near`."""
        out = np.empty(len(self._slots))
        for k, (start, nq, _) in enumerate(self._slots):
            if nq == 2:
                angle = math.atan2(q[start + 1], q[start])
                out[k] = near[k] + (angle - near[k] + math.pi) % (2 * math.pi) - math.pi
            else:
                out[k] = q[start]
        return out

    def tool_pose(self, theta: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, self.q(theta))
        return self.data.oMf[self.model.getFrameId(self.tool)].copy()

    def solve(self, target: pin.SE3, starts: list[np.ndarray], stop_after: Callable[[int, int], bool]) -> list[np.ndarray]:
        """Joint angles that put the tool frame at `target` within SOLVED_M / SOLVED_RAD, one
        per start that gets there (pink's QP steps, SOLVE_STEPS at most per start);
        `stop_after(k, found)` ends the search early."""
        pose = FrameTask(self.tool, position_cost=1.0, orientation_cost=ORIENTATION_WEIGHT_M)
        pose.set_target(target)
        posture = PostureTask(cost=SOLVE_POSTURE_COST)
        solutions: list[np.ndarray] = []
        for k, start in enumerate(starts):
            configuration = Configuration(self.model, self.data, self.q(start))
            posture.set_target(configuration.q.copy())
            for _ in range(SOLVE_STEPS):
                error = pin.log6(configuration.get_transform_frame_to_world(self.tool).actInv(target)).vector
                if np.linalg.norm(error[:3]) <= SOLVED_M and np.linalg.norm(error[3:]) <= SOLVED_RAD:
                    solutions.append(self.angles(configuration.q, start))
                    break
                v = solve_ik(configuration, [pose, posture], SOLVE_DT_S, solver=QP_SOLVER,
                             limits=[self.position_limit], safety_break=False)
                configuration.integrate_inplace(v, SOLVE_DT_S)
            if stop_after(k, len(solutions)):
                break
        return solutions

    def random_starts(self, first: np.ndarray, n: int, seed: int = 0) -> list[np.ndarray]:
        """`first`, then n - 1 configurations drawn within the limits (a fixed seed: repeatable)."""
        rng = np.random.default_rng(seed)
        lower = np.where(np.isfinite(self.lower), self.lower, first - np.pi)
        upper = np.where(np.isfinite(self.upper), self.upper, first + np.pi)
        return [np.clip(first, lower, upper)] + list(rng.uniform(lower, upper, (n - 1, len(first))))


class ArmIk:
    """Differential IK of one arm: a joint setpoint that follows a moving tool pose.

    Each control period is one pink QP step on the arm's chain: the tool frame moves towards
    the target (with feed-forward `twist`, at most max_linear/angular_speed), the posture pulls
    with a weight far below it (the seventh degree of freedom), and the joint position and
    velocity limits are constraints of the QP. A joint at its limit is therefore not clipped
    behind the solver's back (which turned the tool away from the path): the other joints
    take over, or the pose error stays where the limit forces it.

    The setpoint `theta` lives on the model (it is integrated, not read back from the sensors),
    so in free space it is exactly on the Cartesian path and the servos track it; `limit_lead`
    keeps it within reach of the measured arm when something blocks the arm, so the push stays
    bounded by the servo's effort.
    """

    def __init__(self, kin: Kinematics, side: str, theta: np.ndarray, posture: np.ndarray | None = None,
                 gains: IkGains = IkGains()) -> None:
        self.kin, self.side, self.gains = kin, side, gains
        self.joints = ARM_JOINTS[side]
        self.tool = f"{side[0]}_gripper_tool_frame"
        self.data = kin.new_data()
        self.theta = np.array(theta, dtype=float)
        self.posture = self.theta.copy() if posture is None else np.array(posture, dtype=float)
        self._chain: tuple[float, IkChain] | None = None
        self._pose_task = FrameTask(self.tool, position_cost=1.0, orientation_cost=ORIENTATION_WEIGHT_M,
                                    lm_damping=TRACK_LM_DAMPING)
        self._posture_task = PostureTask(cost=gains.posture_cost)

    def chain(self, others: Mapping[str, float]) -> IkChain:
        """The arm's chain placed by the torso height in `others` (rebuilt when the torso moved)."""
        torso = float(others.get(TORSO_JOINT, 0.0))
        if self._chain is None or abs(self._chain[0] - torso) > TORSO_MOVED_M:
            self._chain = (torso, IkChain(self.kin, self.side, others))
        return self._chain[1]

    def _q(self, others: Mapping[str, float], theta: np.ndarray) -> np.ndarray:
        return self.kin.configuration({**others, **dict(zip(self.joints, theta))})

    def tool_pose(self, others: Mapping[str, float], theta: np.ndarray | None = None) -> pin.SE3:
        theta = self.theta if theta is None else theta
        return self.kin.frame_pose(self.data, self._q(others, theta), self.tool)

    def step(self, others: Mapping[str, float], target: pin.SE3, twist: np.ndarray, dt: float) -> np.ndarray:
        """Moves the setpoint one period towards `target` (with feed-forward `twist`); returns dθ/dt."""
        chain = self.chain(others)
        configuration = Configuration(chain.model, chain.data, chain.q(self.theta))
        current = configuration.get_transform_frame_to_world(self.tool)
        command = twist + self.gains.pose_gain * pose_error(current, target)
        command[:3] = _capped(command[:3], self.gains.max_linear_speed)
        command[3:] = _capped(command[3:], self.gains.max_angular_speed)
        self._pose_task.set_target(pin.SE3(pin.exp3(command[3:] * dt) @ current.rotation,
                                           current.translation + command[:3] * dt))
        self._posture_task.set_target(chain.q(self.posture))
        self._posture_task.gain = min(1.0, self.gains.posture_gain * dt)
        v = solve_ik(configuration, [self._pose_task, self._posture_task], dt, solver=QP_SOLVER,
                     limits=[chain.position_limit, chain.velocity_limit], safety_break=False)
        velocity = chain.velocity(v)
        self.theta = np.clip(self.theta + velocity * dt, chain.lower, chain.upper)
        return velocity

    def solve(self, others: Mapping[str, float], target: pin.SE3) -> np.ndarray | None:
        """Joint angles within the limits that put the tool frame at `target`, nearest the setpoint.

        Differential steps only go downhill: from the untucked arm, the gripper level at
        shoulder height needs the forearm rolled by more than 2 rad past the wrist's flex
        limit, and steps from there stall at that limit. This searches from several starts
        (the setpoint first, then SOLVE_STARTS - 1 random ones). None if no start gets there.
        """
        chain = self.chain(others)

        def enough(k: int, found: int) -> bool:
            return (k == 0 and found > 0) or found == 2   # the setpoint's own basin, or the nearer of two

        solutions = chain.solve(target, chain.random_starts(self.theta, SOLVE_STARTS), enough)
        return min(solutions, key=lambda theta: float(np.linalg.norm(theta - self.theta)), default=None)

    def limit_lead(self, measured: np.ndarray, lead: float) -> None:
        """Keeps the setpoint within `lead` rad of the measured joints."""
        self.theta = np.clip(self.theta, measured - lead, measured + lead)


def _capped(vector: np.ndarray, norm: float) -> np.ndarray:
    length = float(np.linalg.norm(vector))
    return vector * (norm / length) if length > norm else vector
