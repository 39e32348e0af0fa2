"""Gripper events from raw sensor samples: contact, bump and slip (no LCM, no threads here).

The fingertip arrays never read zero: every cell has its own offset. The service learns each
cell's baseline while nothing touches the fingertip (a running median of quiet samples), and
measures contact as the force above it. A bump is a spike of high-pass filtered acceleration:
gravity and slow arm motion are filtered out, impacts are not. Slip is the grip's pressure
giving way while the gripper holds something: the share of the grip force lost within
SLIP_WINDOW_S, as when the object is pulled out, slides out or the grip loosens. (The centre of
pressure is no slip signal here: an ordinary lift moves it by up to 15 mm as the contact
shifts between the object's corners, with nothing sliding.)
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from pr2_description import FINGERTIP_CELLS

CONTACT, BUMP, SLIP = "contact", "bump", "slip"
EVENT_KINDS = (CONTACT, BUMP, SLIP)
FINGERS = ("left_finger", "right_finger")
CELLS_PER_FINGERTIP = len(FINGERTIP_CELLS)

# Defaults, chosen on the simulated PR2 (docs/gripper.md has the measured figures).
DEFAULT_CONTACT_N = 0.5     # ~5 sigma of a fingertip's summed cell noise (22 x 0.02 N)
DEFAULT_BUMP_MPS2 = 12.0    # smooth arm motions peak below ~9 m/s^2, a swing into a wall at 20-45
DEFAULT_SLIP = 0.3          # 30 % of the grip force lost within SLIP_WINDOW_S (a lift loses < 3 %)

BASELINE_WINDOW = 25        # quiet samples in the running median (1 s at 25 Hz)
BASELINE_MIN_SAMPLES = 10   # before this many, contact and slip are not measured
QUIET_CELL_N = 0.1          # a sample is quiet when no cell is this far above its baseline
HOLD_MIN_N = 1.0            # both fingertips at least this loaded (and a stall to start): holding
SLIP_WINDOW_S = 0.2         # the grip force now is compared with the one this long ago
HIGH_PASS_HZ = 10.0         # bump filter cut-off
MAX_ACCEL_GAP_S = 0.1       # a longer gap between accelerometer samples restarts the filter


@dataclass(frozen=True)
class Thresholds:
    """The level at which each kind of event fires (contact N, bump m/s^2, slip fraction)."""

    contact_n: float = DEFAULT_CONTACT_N
    bump_mps2: float = DEFAULT_BUMP_MPS2
    slip: float = DEFAULT_SLIP

    def overridden(self, contact_n: float = 0.0, bump_mps2: float = 0.0, slip: float = 0.0) -> "Thresholds":
        """These thresholds with every non-zero argument put in (0 keeps the default)."""
        return replace(self, contact_n=contact_n or self.contact_n, bump_mps2=bump_mps2 or self.bump_mps2,
                       slip=slip or self.slip)

    def of(self, kind: str) -> float:
        return {CONTACT: self.contact_n, BUMP: self.bump_mps2, SLIP: self.slip}[kind]


@dataclass(frozen=True)
class Reading:
    """One measurement of one kind of event at a sensor sample's stamp (sim s)."""

    stamp: float
    kind: str
    magnitude: float
    finger: str = ""


@dataclass(frozen=True)
class TactileReadings:
    """What one fingertip-array sample says."""

    stamp: float
    baseline_ready: bool
    contact_force: tuple[float, float]   # N above baseline, per fingertip
    slip: float
    holding: bool
    readings: tuple[Reading, ...]        # contact and slip, once the baseline is ready


class FingertipBaseline:
    """Each cell's offset: the running median of the samples in which nothing touched."""

    def __init__(self) -> None:
        self._quiet: deque[np.ndarray] = deque(maxlen=BASELINE_WINDOW)
        self.value = np.zeros((2, CELLS_PER_FINGERTIP))

    @property
    def ready(self) -> bool:
        return len(self._quiet) >= BASELINE_MIN_SAMPLES

    def update(self, cells: np.ndarray) -> None:
        """Takes the sample unless some cell is pressed; until ready, takes every sample.

        Only pressure above the baseline makes a sample non-quiet: a baseline learnt while
        something touched reads too high afterwards, and falls back as quiet samples come.
        """
        if self.ready and np.any(cells - self.value > QUIET_CELL_N):
            return
        self._quiet.append(cells)
        self.value = np.median(np.stack(self._quiet), axis=0)


class TactileDetector:
    """Contact and slip of one gripper from its two fingertip arrays."""

    def __init__(self) -> None:
        self.baseline = FingertipBaseline()
        self.holding = False
        self._history: deque[tuple[float, float, bool]] = deque()   # stamp, grip force, holding

    def update(self, stamp: float, cells: np.ndarray, stalled: bool, releasing: bool = False) -> TactileReadings:
        """cells: (2, 22) forces (N) of the left and right fingertip.

        stalled: the fingers stopped on something; releasing: the gripper is being opened on
        purpose, so the grip force going away is no slip.
        """
        self.baseline.update(cells)
        if not self.baseline.ready:
            return TactileReadings(stamp, False, (0.0, 0.0), 0.0, False, ())
        force = (cells - self.baseline.value).sum(axis=1)
        loaded = force.min() >= HOLD_MIN_N
        # Holding starts with a stall on a loaded grip and lasts while both fingertips stay
        # loaded: the stall flag flickers when the arm shakes the fingers.
        self.holding = bool(loaded and (stalled or self.holding) and not releasing)
        if releasing:
            self._history.clear()
        slip = self._slip(stamp, float(force.sum()))
        strongest = int(np.argmax(force))
        readings = (Reading(stamp, CONTACT, float(force[strongest]), FINGERS[strongest]),
                    Reading(stamp, SLIP, slip))
        return TactileReadings(stamp, True, (float(force[0]), float(force[1])), slip, self.holding, readings)

    def _slip(self, stamp: float, grip: float) -> float:
        """The share of the grip force of SLIP_WINDOW_S ago that is gone, if that was a hold."""
        self._history.append((stamp, grip, self.holding))
        while len(self._history) > 1 and self._history[1][0] <= stamp - SLIP_WINDOW_S:
            self._history.popleft()
        then, then_grip, was_holding = self._history[0]
        if not was_holding or stamp - then < 0.75 * SLIP_WINDOW_S:
            return 0.0
        return max(0.0, (then_grip - grip) / then_grip)


class BumpDetector:
    """First-order high-pass of each accelerometer axis; the bump is the filtered vector's norm."""

    def __init__(self, cutoff_hz: float = HIGH_PASS_HZ) -> None:
        self._rc = 1.0 / (2.0 * math.pi * cutoff_hz)
        self._last: tuple[float, np.ndarray] | None = None
        self._filtered = np.zeros(3)

    def update(self, stamp: float, acceleration: np.ndarray) -> Reading:
        last, self._last = self._last, (stamp, acceleration)
        if last is None or not 0.0 < stamp - last[0] <= MAX_ACCEL_GAP_S:
            self._filtered = np.zeros(3)
            return Reading(stamp, BUMP, 0.0)
        alpha = self._rc / (self._rc + stamp - last[0])
        self._filtered = alpha * (self._filtered + acceleration - last[1])
        return Reading(stamp, BUMP, float(np.linalg.norm(self._filtered)))


class EdgeTrigger:
    """Turns a stream of readings into events: one per crossing of the threshold.

    Contact re-arms once the force falls below half the threshold (no chatter on a steady
    touch); bumps and slips are brief, and re-arm after REFIRE_AFTER_S below the threshold.
    """

    REFIRE_AFTER_S = 0.3

    def __init__(self, kind: str, threshold: float) -> None:
        self.kind, self.threshold = kind, threshold
        self._armed = True
        self._last_above = -math.inf

    def update(self, reading: Reading) -> bool:
        above = reading.magnitude >= self.threshold
        if above:
            self._last_above = reading.stamp
            fire, self._armed = self._armed, False
            return fire
        if self.kind == CONTACT:
            self._armed = self._armed or reading.magnitude < 0.5 * self.threshold
        else:
            self._armed = self._armed or reading.stamp - self._last_above >= self.REFIRE_AFTER_S
        return False
