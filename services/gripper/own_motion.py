"""The palm acceleration the arm's own commanded motion predicts, so a wave is no bump.

The accelerometer feels every motion of the palm: a fast wave swings it at several m/s^2, which
the bump filter passes as readily as a tap on a wall. The arm service streams what it commands
(`joint_command`: positions and velocities). Pinocchio turns each command, with the measured
angles of the joints it leaves alone, into the palm's velocity in the base frame; the change
from one command to the next is the acceleration the commanded motion asks of the palm. The
bump detector subtracts it (in the palm frame) from each accelerometer sample.

Why the commanded motion and not the joint states: a rigid arm that hits a wall decelerates
with its palm, so the measured joints say exactly what the accelerometer says, and subtracting
them would cancel the bump itself. The command does not know about the wall. What is left
after the subtraction is the servo's tracking error and whatever the world did to the hand.
The base's own acceleration (at most 2 m/s^2) is not predicted.
"""
from __future__ import annotations

import math
import threading
from collections import deque

import numpy as np
import pinocchio as pin

from pr2_description import ACCELEROMETER_FRAMES, ARM_JOINTS, SIDES, TORSO_JOINT, configuration, model

COMMAND_STALE_S = 0.1    # a command older than this no longer moves its joint (the bridge holds it)
MIN_DIFFERENCE_S = 0.005  # half the stream's period: two commands closer than this (a late process
                          # catching up) make no acceleration, only noise
KEEP_S = 0.5             # predictions kept per side, for samples that arrive late


class CommandedMotion:
    """Per palm: the acceleration (palm frame, m/s^2, gravity excluded) the commands predict."""

    def __init__(self) -> None:
        self._model = model()
        self._data = self._model.createData()
        self._frames = {side: self._model.getFrameId(ACCELEROMETER_FRAMES[side]) for side in SIDES}
        self._drives = {side: set(ARM_JOINTS[side]) | {TORSO_JOINT} for side in SIDES}
        self._measured: dict[str, float] = {}
        self._commanded: dict[str, tuple[float, float, float]] = {}   # joint: stamp, position, velocity
        self._last: dict[str, tuple[float, np.ndarray]] = {}          # side: stamp, palm velocity (base)
        self._predicted: dict[str, deque[tuple[float, np.ndarray]]] = {side: deque() for side in SIDES}
        self._lock = threading.Lock()

    def on_joint_states(self, names: list[str], positions: list[float]) -> None:
        """The angles of the joints no command moves (and where every joint is)."""
        with self._lock:
            self._measured.update(zip(names, positions))

    def on_command(self, stamp: float, names: list[str], positions: list[float], velocities: list[float]) -> None:
        """One command of the arm's stream: a new prediction for each palm it moves."""
        if not math.isfinite(stamp) or len(positions) != len(names) or len(velocities) != len(names):
            return
        with self._lock:
            for name, position, velocity in zip(names, positions, velocities):
                if math.isfinite(position) and math.isfinite(velocity):
                    self._commanded[name] = (stamp, position, velocity)
            for side in SIDES:
                if self._drives[side].intersection(names):
                    self._predict(side, stamp)

    def predicted(self, side: str, stamp: float) -> np.ndarray:
        """The commanded palm acceleration at `stamp`: interpolated, zero when nothing is commanded."""
        with self._lock:
            history = self._predicted[side]
            if not history or stamp > history[-1][0] + COMMAND_STALE_S or stamp < history[0][0]:
                return np.zeros(3)
            times = np.fromiter((t for t, _ in history), float, len(history))
            k = int(np.searchsorted(times, stamp))
            if k >= len(history):
                return history[-1][1]
            if k == 0 or times[k] == stamp:
                return history[k][1]
            (t0, a0), (t1, a1) = history[k - 1], history[k]
            return a0 + (a1 - a0) * (stamp - t0) / (t1 - t0)

    def _predict(self, side: str, stamp: float) -> None:
        last = self._last.get(side)
        if last is not None and 0.0 <= stamp - last[0] < MIN_DIFFERENCE_S:
            return
        moving = {name: (angle, speed) for name, (when, angle, speed) in self._commanded.items()
                  if stamp - when <= COMMAND_STALE_S}
        q, v = configuration({**self._measured, **{name: angle for name, (angle, _) in moving.items()}},
                             {name: speed for name, (_, speed) in moving.items()})
        frame = self._frames[side]
        pin.forwardKinematics(self._model, self._data, q, v)
        pin.updateFramePlacement(self._model, self._data, frame)
        velocity = pin.getFrameVelocity(self._model, self._data, frame, pin.LOCAL_WORLD_ALIGNED).linear.copy()
        rotation = self._data.oMf[frame].rotation
        self._last[side] = (stamp, velocity)
        history = self._predicted[side]
        if last is None or not 0.0 < stamp - last[0] <= COMMAND_STALE_S:
            acceleration = np.zeros(3)     # the stream (re)starts: no change to measure yet
        else:
            acceleration = rotation.T @ ((velocity - last[1]) / (stamp - last[0]))
        if history and stamp <= history[-1][0]:
            return
        history.append((stamp, acceleration))
        while history and history[0][0] < stamp - KEEP_S:
            history.popleft()
