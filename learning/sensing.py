"""What the learner senses, over LCM: scans from perception, and the snapshots its verification
functions judge (the head camera image, the gripper's gap and contact, the tool frame).

It listens to a sensor only while an action's verification function needs it: the gripper's
50 Hz streams and tf cost every message's decoding, and a light switch's verdict needs neither.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from lcmtypes import gripper_signals_t, gripper_state_t, rgbd_snapshot_goal_t, rgbd_snapshot_result_t
from learning.verify import Snapshot
from pr2_description import TOOL_FRAMES
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.frames import FrameError, Transform, TransformBuffer
from rosco.images import decode_cloud, decode_rgb
from rosco.channels import RGBD_SNAPSHOT

FIXED_FRAME = "odom"
SCAN_STRIDE = 2               # 320 x 240 cloud points: 3,000 candidates within a 25 cm ball
AFTER_STRIDE = 16             # the "after" snapshot needs the image only
SNAPSHOT_TIMEOUT_S = 30.0     # two renders (640x480 and 1280x960) on a busy host
CONTACT_N = 0.5               # both fingertips this far above their baseline: touching something
SENSOR_WAIT_S = 2.0           # for a first gripper or tf message after subscribing


class SensingError(UserError):
    """A sensor did not answer: the try cannot be judged."""


def _pose(msg) -> Transform:
    return Transform.from_xyz_quat(msg.position, msg.orientation)


@dataclass(frozen=True)
class Scan:
    """One registered RGB-D capture with its high-resolution image, in the fixed frame."""

    stamp: float
    rgb: np.ndarray                 # 640x480 head camera
    rgb_jpeg: bytes
    cloud: np.ndarray               # n x 3, fixed frame
    hires: np.ndarray | None        # 1280x960
    hires_jpeg: bytes
    hires_K: np.ndarray | None
    hires_camera: Transform | None  # its optical frame in the fixed frame


class Sensors:
    def __init__(self, bus: Bus, clock: Clock) -> None:
        self.bus, self.clock = bus, clock
        self._snapshots = ActionClient(bus, clock, RGBD_SNAPSHOT, lost_timeout=5.0)
        self._lock = threading.Lock()
        self._tf: TransformBuffer | None = None
        self._grippers: dict[str, tuple[object, object]] = {}
        self._state: dict[str, gripper_state_t] = {}
        self._signals: dict[str, gripper_signals_t] = {}

    def close(self) -> None:
        self._snapshots.close()
        with self._lock:
            for subs in self._grippers.values():
                for sub in subs:
                    self.bus.unsubscribe(sub)
            if self._tf is not None:
                self._tf.close()

    def scan(self, hires: bool, cancelled: threading.Event) -> Scan:
        goal = rgbd_snapshot_goal_t()
        goal.frame, goal.stride, goal.with_hires = FIXED_FRAME, SCAN_STRIDE if hires else AFTER_STRIDE, hires
        handle = self._snapshots.send_goal(goal, server_timeout=5.0)
        deadline = self.clock.now() + SNAPSHOT_TIMEOUT_S
        while not handle.wait(0.05):
            if cancelled.is_set() or self.clock.now() > deadline:
                handle.cancel()
                raise SensingError("perception/snapshot was cancelled" if cancelled.is_set() else
                                   f"perception/snapshot took longer than {SNAPSHOT_TIMEOUT_S:g} s")
        if handle.status is not GoalStatus.SUCCEEDED or handle.result is None:
            raise SensingError(f"perception/snapshot ended {handle.status.name if handle.status else 'LOST'}"
                               f"{': ' + handle.text if handle.text else ''}")
        result: rgbd_snapshot_result_t = handle.result
        _, xyz, _ = decode_cloud(bytes(result.cloud))
        fine = fine_K = fine_camera = None
        if result.has_hires:
            # The hires camera's pose is given in base_footprint, as the RGB camera's is: the
            # fixed frame's camera pose and the RGB camera's pose in the base give the base.
            fixed_from_base = _pose(result.camera_pose) * _pose(result.rgb.camera_pose).inverse()
            fine = decode_rgb(bytes(result.hires.data))
            fine_K = np.array(result.hires.info.K, dtype=float).reshape(3, 3)
            fine_camera = fixed_from_base * _pose(result.hires.camera_pose)
        return Scan(result.header.utime / 1e6, decode_rgb(bytes(result.rgb.data)), bytes(result.rgb.data),
                    xyz.astype(np.float64), fine, bytes(result.hires.data) if result.has_hires else b"",
                    fine_K, fine_camera)

    def snapshot(self, needs: tuple[str, ...], side: str, rgb: np.ndarray | None) -> Snapshot:
        """The snapshot a verification function reads (only the fields it `needs`)."""
        gap = contact = tool = None
        if "gripper_gap_m" in needs or "in_contact" in needs:
            state, signals = self._gripper(side)
            gap = state.gap
            contact = bool(signals.baseline_ready and min(signals.contact_force) > CONTACT_N)
        if "tool_xyz" in needs:
            frames = self._frames()
            # A buffer made just now knows no frame until robot_state's next tf message.
            frames.wait_for(FIXED_FRAME, TOOL_FRAMES[side], SENSOR_WAIT_S)
            try:
                tool = frames.lookup(FIXED_FRAME, TOOL_FRAMES[side], wait_s=1.0).translation
            except FrameError as err:
                raise SensingError(f"no {side} tool frame on tf: {err} (is robot_state running?)") from None
        return Snapshot(rgb=rgb if "rgb" in needs else None, gripper_gap_m=gap, tool_xyz=tool, in_contact=contact)

    def _frames(self) -> TransformBuffer:
        with self._lock:
            if self._tf is None:
                self._tf = TransformBuffer(self.bus, self.clock)
            return self._tf

    def _gripper(self, side: str) -> tuple[gripper_state_t, gripper_signals_t]:
        with self._lock:
            if side not in self._grippers:
                self._grippers[side] = (
                    self.bus.subscribe(f"gripper/{side}/state", gripper_state_t,
                                       lambda msg: self._state.__setitem__(side, msg)),
                    self.bus.subscribe(f"gripper/{side}/signals", gripper_signals_t,
                                       lambda msg: self._signals.__setitem__(side, msg)))
        if not self.clock.wait_until(lambda: side in self._state and side in self._signals, SENSOR_WAIT_S):
            raise SensingError(f"no gripper/{side}/state or gripper/{side}/signals within {SENSOR_WAIT_S:g} s: "
                               f"are sim_bridge and the gripper service running?")
        return self._state[side], self._signals[side]
