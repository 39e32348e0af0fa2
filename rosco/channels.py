"""The one registry of LCM channels: who publishes what, of which type, how often.

`rosco channels` prints it; `rosco log show` decodes by it; the fuzz test sends
garbage to every channel a process subscribes to. A process that adds a channel
adds it here.
"""
from __future__ import annotations

from dataclasses import dataclass

import lcmtypes

MAX_CHANNEL_LENGTH = 63  # LCM's limit


@dataclass(frozen=True)
class Channel:
    name: str
    type: type
    publisher: str
    rate_hz: float | None  # None: on event
    subscribers: tuple[str, ...] = ()
    description: str = ""

    @property
    def type_name(self) -> str:
        return f"lcmtypes.{self.type.__name__}"

    @property
    def rate_text(self) -> str:
        return "on event" if self.rate_hz is None else f"{self.rate_hz:g} Hz"


@dataclass(frozen=True)
class ActionSpec:
    """An action's name and typed payloads; its five channels derive from the name."""

    name: str
    goal: type
    feedback: type
    result: type
    server: str
    clients: tuple[str, ...] = ()
    description: str = ""

    def channel(self, part: str) -> str:
        return f"actions/{self.name}/{part}"

    def channels(self) -> list[Channel]:
        srv, cli = self.server, self.clients
        what = self.description or self.name
        return [
            Channel(self.channel("goal"), lcmtypes.action_goal_t, "clients", None, (srv,),
                    f"{what}: goals (payload {self.goal.__name__})"),
            Channel(self.channel("cancel"), lcmtypes.goal_id_t, "clients", None, (srv,),
                    f"{what}: cancel by id, by stamp or all"),
            Channel(self.channel("status"), lcmtypes.goal_status_array_t, srv, 10.0, cli,
                    f"{what}: status heartbeat"),
            Channel(self.channel("feedback"), lcmtypes.action_feedback_t, srv, None, cli,
                    f"{what}: feedback (payload {self.feedback.__name__})"),
            Channel(self.channel("result"), lcmtypes.action_result_t, srv, None, cli,
                    f"{what}: results (payload {self.result.__name__})"),
        ]


PING = ActionSpec("ping", lcmtypes.ping_goal_t, lcmtypes.ping_feedback_t, lcmtypes.ping_result_t,
                  server="diagnostics", clients=("rosco ping", "rosco demo"),
                  description="round trip to a live process")

BENCH_NOOP = ActionSpec("bench_noop", lcmtypes.ping_goal_t, lcmtypes.ping_feedback_t,
                        lcmtypes.ping_result_t, server="rosco bench", clients=("rosco bench",),
                        description="no-op action of `rosco bench action-latency`")

SNAPSHOT = ActionSpec("camera/snapshot", lcmtypes.snapshot_goal_t, lcmtypes.empty_t,
                      lcmtypes.snapshot_result_t, server="sim_bridge", clients=("perception",),
                      description="one RGB(-D) snapshot with camera info and camera pose")
RESET_ROBOT = ActionSpec("sim/reset_robot", lcmtypes.reset_robot_goal_t, lcmtypes.empty_t,
                         lcmtypes.reset_robot_result_t, server="sim_bridge",
                         clients=("experiments", "tests"),
                         description="EVALUATION ONLY: put the robot at a (random) start pose")

# --- services/arm actions (one block per service, so each can be edited on its own) ---
ARM_ACTIONS: tuple[ActionSpec, ...] = ()
# --- services/gripper actions ---
GRIPPER_ACTIONS: tuple[ActionSpec, ...] = ()
# --- services/base actions ---
BASE_ACTIONS: tuple[ActionSpec, ...] = ()
# --- services/perception actions ---
PERCEPTION_ACTIONS: tuple[ActionSpec, ...] = ()

ACTIONS: tuple[ActionSpec, ...] = (PING, BENCH_NOOP, SNAPSHOT, RESET_ROBOT, *ARM_ACTIONS, *GRIPPER_ACTIONS,
                                   *BASE_ACTIONS, *PERCEPTION_ACTIONS)

# The sim bridge's nominal rates, in sim time. Physics, PyBullet's joint motors (the servo
# loops) and the bridge's tick (commands in) run at PHYSICS_HZ. (PyBullet's sub-steps would
# be cheaper, but they scale every motor's force limit by their number: no compliance.)
PHYSICS_HZ = 240.0
CLOCK_HZ = 120.0
JOINT_STATES_HZ = 100.0
ODOM_HZ = 50.0
LASER_HZ = 20.0
TACTILE_HZ = 25.0
ACCEL_HZ = 100.0
GRIPPER_STATE_HZ = 50.0
GROUND_TRUTH_HZ = 10.0

TOPICS: tuple[Channel, ...] = (
    Channel("clock", lcmtypes.sim_clock_t, "sim_bridge", CLOCK_HZ, ("every process",),
            "sim time; every process's clock follows it when present"),
    Channel("joint_states", lcmtypes.joint_state_t, "sim_bridge", JOINT_STATES_HZ,
            ("arm", "gripper", "robot_state"),
            "every joint of the PR2 (arms, torso, head, fingers) and the gripper gaps"),
    Channel("base/odom", lcmtypes.odometry_t, "sim_bridge", ODOM_HZ, ("base", "robot_state"),
            "wheel odometry (drifts), odom -> base_footprint"),
    Channel("base/scan", lcmtypes.laser_scan_t, "sim_bridge", LASER_HZ, ("base",),
            "base laser: 640 beams over +-2.2689 rad, 0.08-10 m"),
    Channel("camera/head_rgb", lcmtypes.compressed_image_t, "sim_bridge", None, ("perception",),
            "head RGB stream (JPEG), at --stream-hz (off by default)"),
    Channel("camera/head_depth", lcmtypes.compressed_image_t, "sim_bridge", None, ("perception",),
            "head depth stream (16-bit PNG, mm), at --stream-hz (off by default)"),
    Channel("gripper/left/tactile", lcmtypes.tactile_t, "sim_bridge", TACTILE_HZ, ("gripper",),
            "left fingertip pressure arrays, 2 x 22 cells"),
    Channel("gripper/right/tactile", lcmtypes.tactile_t, "sim_bridge", TACTILE_HZ, ("gripper",),
            "right fingertip pressure arrays, 2 x 22 cells"),
    Channel("gripper/left/accel", lcmtypes.accelerometer_t, "sim_bridge", ACCEL_HZ, ("gripper",),
            "left gripper accelerometer, palm frame, gravity included"),
    Channel("gripper/right/accel", lcmtypes.accelerometer_t, "sim_bridge", ACCEL_HZ, ("gripper",),
            "right gripper accelerometer, palm frame, gravity included"),
    Channel("gripper/left/state", lcmtypes.gripper_state_t, "sim_bridge", GRIPPER_STATE_HZ, ("gripper",),
            "left gripper gap, effort, stalled"),
    Channel("gripper/right/state", lcmtypes.gripper_state_t, "sim_bridge", GRIPPER_STATE_HZ, ("gripper",),
            "right gripper gap, effort, stalled"),
    Channel("tf", lcmtypes.tf_t, "robot_state, base, perception, executive", 50.0,
            ("arm", "base", "perception", "executive", "rosco frames"),
            "frame tree edges: robot links, odom -> base_footprint, map -> odom, named frames"),
    Channel("joint_command", lcmtypes.joint_command_t, "arm", None, ("sim_bridge",),
            "position targets with velocity and maximum effort, any arm/torso/head joints"),
    Channel("base/cmd_vel", lcmtypes.twist_t, "base", None, ("sim_bridge",),
            "base velocity in the base frame; stops after 0.2 s without a command"),
    Channel("gripper/command", lcmtypes.gripper_command_t, "gripper", None, ("sim_bridge",),
            "gripper gap (m) with a maximum effort (N)"),
    Channel("run_stop", lcmtypes.run_stop_t, "operator", None, ("sim_bridge",),
            "engaged: every joint holds and the base stops until released"),
    Channel("sim/ground_truth", lcmtypes.ground_truth_t, "sim_bridge", GROUND_TRUTH_HZ,
            ("tests", "experiments"),
            "EVALUATION ONLY: true robot pose and mechanism states; no service may read it"),
    Channel("process_status", lcmtypes.process_status_t, "launcher", 1.0, ("rosco ps",),
            "table of the launched processes"),
    Channel("bench/ping", lcmtypes.ping_goal_t, "rosco bench", None, ("rosco bench",),
            "raw LCM ping of `rosco bench action-latency`"),
    Channel("bench/pong", lcmtypes.ping_goal_t, "rosco bench", None, ("rosco bench",),
            "raw LCM pong (the ping's bytes sent back)"),
)


# --- services/arm topics ---
ARM_TOPICS: tuple[Channel, ...] = ()
# --- services/gripper topics ---
GRIPPER_TOPICS: tuple[Channel, ...] = ()
# --- services/base topics ---
BASE_TOPICS: tuple[Channel, ...] = ()
# --- services/perception topics ---
PERCEPTION_TOPICS: tuple[Channel, ...] = ()


def all_channels() -> list[Channel]:
    channels = [*TOPICS, *ARM_TOPICS, *GRIPPER_TOPICS, *BASE_TOPICS, *PERCEPTION_TOPICS]
    for action in ACTIONS:
        channels.extend(action.channels())
    return channels


def by_name() -> dict[str, Channel]:
    return {c.name: c for c in all_channels()}


def subscribed_by(process: str) -> list[Channel]:
    return [c for c in all_channels() if process in c.subscribers or "every process" in c.subscribers]


def types_by_fingerprint() -> dict[bytes, type]:
    """Every generated type, keyed by the 8-byte fingerprint that starts its encoding."""
    found: dict[bytes, type] = {}
    for name in dir(lcmtypes):
        cls = getattr(lcmtypes, name)
        if isinstance(cls, type) and hasattr(cls, "_get_packed_fingerprint"):
            found[cls._get_packed_fingerprint()] = cls
    return found
