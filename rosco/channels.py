"""The one registry of LCM channels: who publishes what, of which type, how often.

`rosco channels` prints it; `rosco log show` decodes by it; the fuzz test sends
garbage to every channel a process subscribes to. A process that adds a channel
adds it here.
"""
from __future__ import annotations

import functools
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
    port: int = 0  # offset from the bus URL's udpm port: a stream of its own (see STREAM_PORTS)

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

BENCH_NOOP = ActionSpec("bench_noop", lcmtypes.empty_t, lcmtypes.empty_t, lcmtypes.empty_t, server="rosco bench", clients=("rosco bench",),
                        description="no-op action of `rosco bench action-latency` (answered inline)")

BENCH_NOOP_THREADED = ActionSpec("bench_noop_threaded", lcmtypes.empty_t, lcmtypes.empty_t, lcmtypes.empty_t, server="rosco bench", clients=("rosco bench",),
                                 description="no-op action of `rosco bench action-latency` (on a worker thread)")

SNAPSHOT = ActionSpec("camera/snapshot", lcmtypes.snapshot_goal_t, lcmtypes.empty_t,
                      lcmtypes.snapshot_result_t, server="sim_bridge", clients=("perception",),
                      description="one RGB(-D) snapshot with camera info and camera pose")
RESET_ROBOT = ActionSpec("sim/reset_robot", lcmtypes.reset_robot_goal_t, lcmtypes.empty_t,
                         lcmtypes.reset_robot_result_t, server="sim_bridge",
                         clients=("experiments", "tests"),
                         description="EVALUATION ONLY: put the robot at a (random) start pose")

# --- services/arm actions (one block per service, so each can be edited on its own) ---
_ARM_CLIENTS = ("executive", "benchmarks")
JOINT_TRAJECTORY = ActionSpec("arm/joint_trajectory", lcmtypes.joint_trajectory_goal_t,
                              lcmtypes.joint_trajectory_feedback_t, lcmtypes.joint_trajectory_result_t,
                              server="arm", clients=_ARM_CLIENTS,
                              description="splined joint-space trajectory through key frames")
TUCK = ActionSpec("arm/tuck", lcmtypes.tuck_goal_t, lcmtypes.arm_motion_feedback_t, lcmtypes.tuck_result_t,
                  server="arm", clients=(*_ARM_CLIENTS, "learner"),
                  description="tuck/untuck each arm with the PR2 tuck action's safe ordering")
VELOCITY_PRIORITY = ActionSpec("arm/velocity_priority", lcmtypes.velocity_priority_goal_t,
                               lcmtypes.velocity_priority_feedback_t, lcmtypes.velocity_priority_result_t,
                               server="arm", clients=_ARM_CLIENTS,
                               description="compliant Cartesian waypoints on a strict schedule")
POSITION_PRIORITY = ActionSpec("arm/position_priority", lcmtypes.position_priority_goal_t,
                               lcmtypes.position_priority_feedback_t, lcmtypes.position_priority_result_t,
                               server="arm", clients=_ARM_CLIENTS,
                               description="straight-line tool move that pushes through resistance")
SAFE_MOVE = ActionSpec("arm/safe_move", lcmtypes.safe_move_goal_t, lcmtypes.arm_motion_feedback_t,
                       lcmtypes.safe_move_result_t, server="arm", clients=_ARM_CLIENTS,
                       description="collision-free move to joint angles (self and sensed scene)")
SPINE = ActionSpec("arm/spine", lcmtypes.spine_goal_t, lcmtypes.arm_motion_feedback_t, lcmtypes.spine_result_t,
                   server="arm", clients=_ARM_CLIENTS, description="torso height")
MOVE_HEAD = ActionSpec("arm/move_head", lcmtypes.move_head_goal_t, lcmtypes.arm_motion_feedback_t,
                       lcmtypes.head_result_t, server="arm", clients=_ARM_CLIENTS,
                       description="head pan/tilt key frames")
LOOK_AT = ActionSpec("arm/look_at", lcmtypes.look_at_goal_t, lcmtypes.arm_motion_feedback_t,
                     lcmtypes.head_result_t, server="arm", clients=_ARM_CLIENTS,
                     description="point the head camera at a point in any frame")
ARM_ACTIONS: tuple[ActionSpec, ...] = (JOINT_TRAJECTORY, TUCK, VELOCITY_PRIORITY, POSITION_PRIORITY, SAFE_MOVE,
                                       SPINE, MOVE_HEAD, LOOK_AT)
# --- services/gripper actions ---
GRIPPER = ActionSpec("gripper", lcmtypes.gripper_goal_t, lcmtypes.gripper_feedback_t, lcmtypes.gripper_result_t,
                     server="gripper", clients=("executive", "benchmarks"),
                     description="gripper to a gap with a maximum effort; closing on an object succeeds, holding")
GRIPPER_WAIT_FOR_EVENT = ActionSpec("gripper/wait_for_event", lcmtypes.gripper_wait_goal_t, lcmtypes.empty_t,
                                    lcmtypes.gripper_wait_result_t, server="gripper", clients=("executive",),
                                    description="ends at the first chosen gripper event (contact, bump, slip)")
GRIPPER_ACTIONS: tuple[ActionSpec, ...] = (GRIPPER, GRIPPER_WAIT_FOR_EVENT)
# --- services/base actions ---
NAVIGATE = ActionSpec("base/navigate", lcmtypes.navigate_goal_t, lcmtypes.navigate_feedback_t,
                      lcmtypes.navigate_result_t, server="base", clients=("executive", "learner", "benchmarks", "experiments"),
                      description="obstacle-aware navigation to a pose in any frame (needs tucked arms)")
NAVIGATE_REFINED = ActionSpec("base/navigate_refined", lcmtypes.navigate_goal_t, lcmtypes.navigate_feedback_t,
                              lcmtypes.navigate_result_t, server="base", clients=("executive", "benchmarks"),
                              description="direct odometry-only move to a nearby pose (no obstacle check)")
BASE_ACTIONS: tuple[ActionSpec, ...] = (NAVIGATE, NAVIGATE_REFINED)
# --- services/perception actions ---
_PERCEPTION_CLIENTS = ("executive", "learner", "tests", "benchmarks")
DETECT_TAGS = ActionSpec("perception/detect_tags", lcmtypes.detect_tags_goal_t, lcmtypes.empty_t,
                         lcmtypes.detect_tags_result_t, server="perception", clients=_PERCEPTION_CLIENTS,
                         description="look for ArUco tags (optionally until given ids are seen); 6-DoF poses")
DETECT_FACE = ActionSpec("perception/detect_face", lcmtypes.detect_face_goal_t, lcmtypes.empty_t,
                         lcmtypes.detect_face_result_t, server="perception", clients=_PERCEPTION_CLIENTS,
                         description="find a face and create a named frame at it; no face is found=false")
RGBD_SNAPSHOT = ActionSpec("perception/snapshot", lcmtypes.rgbd_snapshot_goal_t, lcmtypes.empty_t,
                           lcmtypes.rgbd_snapshot_result_t, server="perception", clients=_PERCEPTION_CLIENTS,
                           description="registered RGB, depth (and hi-res RGB) with the point cloud in any frame")
PERCEPTION_ACTIONS: tuple[ActionSpec, ...] = (DETECT_TAGS, DETECT_FACE, RGBD_SNAPSHOT)

_LEARN_CLIENTS = ("rosco learn", "experiments")
LEARN_INIT = ActionSpec("learner/init", lcmtypes.learn_init_goal_t, lcmtypes.learn_feedback_t,
                        lcmtypes.learn_init_result_t, server="learner", clients=_LEARN_CLIENTS,
                        description="a new action: a behavior at a deployment, its verification, its complement")
LEARN_CLASSIFY = ActionSpec("learner/classify", lcmtypes.learn_classify_goal_t, lcmtypes.learn_feedback_t,
                            lcmtypes.learn_classify_result_t, server="learner", clients=("executive",),
                            description="scan and pick where to act: the active query (train) or the best point")
LEARN_REPORT = ActionSpec("learner/report_result", lcmtypes.learn_report_goal_t, lcmtypes.learn_feedback_t,
                          lcmtypes.learn_report_result_t, server="learner", clients=("executive",),
                          description="a try ended: verify it from the sensors, label it, retrain")
LEARN_PRACTICE = ActionSpec("learner/practice", lcmtypes.learn_practice_goal_t, lcmtypes.learn_feedback_t,
                            lcmtypes.learn_practice_result_t, server="learner", clients=_LEARN_CLIENTS,
                            description="practise an action and its complement from the practice poses")
LEARN_STATUS = ActionSpec("learner/status", lcmtypes.learn_status_goal_t, lcmtypes.learn_feedback_t,
                          lcmtypes.learn_status_result_t, server="learner", clients=_LEARN_CLIENTS,
                          description="the learner's actions: labels, classifier, stop reason")
# A learning node's modes: try where the learner asks (train), act where it predicts success
# (execute), or act at the user's rough point, judged but never learned from (baseline: the
# experiments' no-learning arm).
LEARNING_MODES = ("train", "execute", "baseline")
LEARN_ACTIONS: tuple[ActionSpec, ...] = (LEARN_INIT, LEARN_CLASSIFY, LEARN_REPORT, LEARN_PRACTICE, LEARN_STATUS)

ACTIONS: tuple[ActionSpec, ...] = (PING, BENCH_NOOP, BENCH_NOOP_THREADED, SNAPSHOT, RESET_ROBOT, *ARM_ACTIONS, *GRIPPER_ACTIONS,
                                   *BASE_ACTIONS, *PERCEPTION_ACTIONS, *LEARN_ACTIONS)

# The sim bridge's nominal rates, in sim time. Physics, PyBullet's joint motors (the servo
# loops) and the bridge's tick (commands in) run at PHYSICS_HZ. (PyBullet's sub-steps would
# be cheaper, but they scale every motor's force limit by their number: no compliance.)
PHYSICS_HZ = 240.0
CLOCK_HZ = 120.0
JOINT_STATES_HZ = 100.0
ODOM_HZ = 50.0
LASER_HZ = 20.0
TACTILE_HZ = 25.0
ACCEL_HZ = 100.0          # samples; they go out ACCEL_BATCH at a time (accelerometer_t.samples)
ACCEL_BATCH = 2
GRIPPER_STATE_HZ = 50.0
GROUND_TRUTH_HZ = 10.0

# udpm hands every datagram of a port to every process listening on that port, and the
# receiver drops what it did not subscribe to only after the kernel copied it and LCM's
# thread read it. The high-rate sensor streams, that most processes never read, therefore
# travel on ports of their own (the bus URL's port plus the offset): a process opens a
# stream's port only once it publishes or subscribes there. Everything else shares port 0.
# The gripper's signals have a port apart from its sensors: it would hear its own otherwise.
# The clock and the action heartbeats stay on port 0: nearly every process needs the clock,
# and a process that listens on one port only waits in LCM's C loop; every further port it
# listens on costs it a select() in Python per message (measured: more than LCM spends
# dropping the datagrams it did not subscribe to).
STREAM_PORTS = {"joint_states": 1, "gripper": 2, "base sensors": 3, "ground truth": 4, "camera streams": 5,
                "gripper signals": 6}
PORT_SPAN = 8  # two sets on one host need base ports at least this far apart

TOPICS: tuple[Channel, ...] = (
    Channel("clock", lcmtypes.sim_clock_t, "sim_bridge", CLOCK_HZ, ("every process",),
            "sim time; every process's clock follows it when present"),
    Channel("joint_states", lcmtypes.joint_state_t, "sim_bridge", JOINT_STATES_HZ,
            ("arm", "robot_state", "gripper"),
            "every joint of the PR2 (arms, torso, head, fingers) and the gripper gaps "
            "(the base listens only as a navigate goal starts: are the arms tucked?)",
            STREAM_PORTS["joint_states"]),
    Channel("base/odom", lcmtypes.odometry_t, "sim_bridge", ODOM_HZ, ("base", "robot_state"),
            "wheel odometry (drifts), odom -> base_footprint", STREAM_PORTS["base sensors"]),
    Channel("base/scan", lcmtypes.laser_scan_t, "sim_bridge", LASER_HZ, ("base",),
            "base laser: 640 beams over +-2.2689 rad, 0.08-10 m", STREAM_PORTS["base sensors"]),
    Channel("camera/head_rgb", lcmtypes.compressed_image_t, "sim_bridge", None, ("perception",),
            "head RGB stream (JPEG), at --stream-hz (off by default)", STREAM_PORTS["camera streams"]),
    Channel("camera/head_depth", lcmtypes.compressed_image_t, "sim_bridge", None, ("perception",),
            "head depth stream (16-bit PNG, mm), at --stream-hz (off by default)", STREAM_PORTS["camera streams"]),
    *(Channel(f"gripper/{side}/{part}", msg_type, "sim_bridge", hz, ("gripper",), f"{side} {what}",
              STREAM_PORTS["gripper"])
      for side in ("left", "right")
      for part, msg_type, hz, what in (
          ("tactile", lcmtypes.tactile_t, TACTILE_HZ, "fingertip pressure arrays, 2 x 22 cells"),
          ("accel", lcmtypes.accelerometer_t, ACCEL_HZ / ACCEL_BATCH,
           f"gripper accelerometer, palm frame, gravity included: {ACCEL_HZ:g} Hz samples, {ACCEL_BATCH} a message"),
          ("state", lcmtypes.gripper_state_t, GRIPPER_STATE_HZ, "gripper gap, effort, stalled"))),
    Channel("tf", lcmtypes.tf_t, "robot_state, base, perception, executive", 50.0,
            ("arm", "base", "perception", "executive", "rosco frames"),
            "frame tree edges: robot links, odom -> base_footprint, map -> odom, named frames"),
    Channel("joint_command", lcmtypes.joint_command_t, "arm", None, ("sim_bridge", "gripper"),
            "position targets with velocity and maximum effort, any arm/torso/head joints"),
    Channel("base/cmd_vel", lcmtypes.twist_t, "base", None, ("sim_bridge",),
            "base velocity in the base frame; stops after 0.2 s without a command"),
    Channel("gripper/command", lcmtypes.gripper_command_t, "gripper", None, ("sim_bridge",),
            "gripper gap (m) with a maximum effort (N)"),
    Channel("run_stop", lcmtypes.run_stop_t, "operator", None, ("sim_bridge", "arm", "gripper", "base"),
            "engaged: every joint holds and the base stops until released"),
    Channel("sim/ground_truth", lcmtypes.ground_truth_t, "sim_bridge", GROUND_TRUTH_HZ,
            ("tests", "experiments"),
            "EVALUATION ONLY: true robot pose and mechanism states; no service may read it",
            STREAM_PORTS["ground truth"]),
    Channel("process_status", lcmtypes.process_status_t, "launcher", 1.0, ("rosco ps",),
            "table of the launched processes"),
    Channel("bench/ping", lcmtypes.ping_goal_t, "rosco bench", None, ("rosco bench",),
            "raw LCM ping of `rosco bench action-latency`"),
    Channel("bench/pong", lcmtypes.ping_goal_t, "rosco bench", None, ("rosco bench",),
            "raw LCM pong (the ping's bytes sent back)"),
)


# --- executive topics ---
EXECUTIVE_TOPICS: tuple[Channel, ...] = (
    Channel("executive/command", lcmtypes.executive_command_t, "rosco CLI", None, ("executive",),
            "run a behavior or one node, stop, step, continue"),
    Channel("executive/status", lcmtypes.executive_status_t, "executive", 2.0, ("rosco CLI",),
            "the run: active node path, each node's outcome and duration, abort reason (also on change)"),
    Channel("executive/trigger", lcmtypes.trigger_t, "rosco trigger", None, ("executive",),
            "wakes `trigger` nodes"),
)
# --- services/arm topics ---
ARM_TOPICS: tuple[Channel, ...] = ()
# --- services/gripper topics ---
GRIPPER_TOPICS: tuple[Channel, ...] = (
    Channel("gripper/events", lcmtypes.gripper_event_t, "gripper", None, ("executive", "lcm-spy"),
            "contact, bump and slip events of both grippers at the service's thresholds"),
    Channel("gripper/left/signals", lcmtypes.gripper_signals_t, "gripper", TACTILE_HZ, ("lcm-spy",),
            "left gripper: fingertip force above baseline, high-passed acceleration, slip, holding",
            STREAM_PORTS["gripper signals"]),
    Channel("gripper/right/signals", lcmtypes.gripper_signals_t, "gripper", TACTILE_HZ, ("lcm-spy",),
            "right gripper: fingertip force above baseline, high-passed acceleration, slip, holding",
            STREAM_PORTS["gripper signals"]),
)
# --- services/base topics ---
BASE_TOPICS: tuple[Channel, ...] = (
    Channel("base/pose", lcmtypes.base_pose_t, "base", LASER_HZ, ("executive", "lcm-spy"),
            "the localizer's estimate of base_footprint in the map, one per laser scan"),
    Channel("base/initial_pose", lcmtypes.base_pose_t, "operator", None, ("base",),
            "where the base is (\"2D pose estimate\"): the localizer searches around it"),
)
# --- services/perception topics ---
WATCH_TAGS_CHANNEL = "perception/watch_tags"
PERCEPTION_TOPICS: tuple[Channel, ...] = (
    Channel("perception/tags", lcmtypes.tag_detections_t, "perception", None, ("executive", "rosco spy"),
            "every capture's ArUco tags with their poses (detect_tags goals, and looks while a watch is alive)"),
    Channel(WATCH_TAGS_CHANNEL, lcmtypes.watch_tags_t, "any listener", None, ("perception",),
            "a watch: look for tags at perception's --tag-hz while it lasts (`rosco frames --watch-tags`)"),
    Channel("clicked_point", lcmtypes.point_stamped_t, "rosco click", None, ("executive",),
            "a 3D point a person picked, in header.frame_id (create_origin waits for one)"),
)


def all_channels() -> list[Channel]:
    channels = [*TOPICS, *EXECUTIVE_TOPICS, *ARM_TOPICS, *GRIPPER_TOPICS, *BASE_TOPICS, *PERCEPTION_TOPICS]
    for action in ACTIONS:
        channels.extend(action.channels())
    return channels


def by_name() -> dict[str, Channel]:
    return {c.name: c for c in all_channels()}


@functools.cache
def _ports() -> dict[str, int]:
    return {c.name: c.port for c in all_channels() if c.port}


def port_offset(channel: str) -> int:
    """Which port a channel travels on: 0, or its stream's offset (STREAM_PORTS)."""
    return _ports().get(channel, 0)


def ports_in_use() -> list[int]:
    """Every port offset a channel travels on, 0 first: what a recorder of everything opens."""
    return [0, *sorted(set(STREAM_PORTS.values()))]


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
