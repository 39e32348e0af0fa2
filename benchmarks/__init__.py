"""Benchmarks of `rosco bench NAME --json`: each module measures one part and prints JSON."""

# name -> (module, what it measures)
BENCHMARKS: dict[str, tuple[str, str]] = {
    "action-latency": ("benchmarks.action_latency",
                       "raw LCM ping-pong vs. no-op action round trip between two processes"),
    "executive": ("benchmarks.executive", "per-transition cost of a 1,000-node behavior vs. bare transitions; load time"),
    "sim": ("benchmarks.sim", "raw PyBullet vs. the full sim bridge (real-time factors), snapshot cost"),
    "perception": ("benchmarks.perception", "tag pose errors at 1 m and 2 m, face frame error, snapshot round trip"),
    "set": ("benchmarks.set", "the launched set vs its simulator alone: real-time factors idle and in a behavior, "
                              "idle CPU per process, memory"),
    "profile": ("benchmarks.profile", "py-spy on every process of the launched default set: CPU and hottest frames"),
    "ik": ("benchmarks.ik", "the arm's IK (pink): random reachable poses of each arm with the torso, level wall-facing poses"),
    "tactile": ("benchmarks.tactile", "bump events in free waves of the arm (should be none) and the delay of a real bump"),
    "learn": ("benchmarks.learn", "one behavior pair learned from scratch, then executed from varied start poses, "
                                  "with the no-learning baseline on the same poses (reduced)"),
    "control": ("benchmarks.control", "halt on cancel, straight-line error, navigate / refined goal errors vs ground truth"),
}
