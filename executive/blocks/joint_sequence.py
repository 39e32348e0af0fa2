"""joint_sequence: a splined joint-space trajectory through key frames, for one or both arms."""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from lcmtypes import joint_key_frame_t, joint_trajectory_goal_t
from pr2_description import ARM_JOINTS
from rosco.channels import JOINT_TRAJECTORY


def arm_angles(side: str) -> Param:
    """7 angles of one arm, shoulder pan to wrist roll, each within its joint's limits in pr2.urdf."""
    return Param(side, "joints", f"{side} arm angles, shoulder pan to wrist roll", None, unit="deg",
                 joints=tuple(ARM_JOINTS[side]))


@register
class JointSequence(Block):
    name = "joint_sequence"
    doc = ("Moves one or both arms through key frames (7 angles per arm in degrees, shoulder pan to wrist "
           "roll), each reached `time` seconds after the previous one. Angles outside the joint limits of "
           "pr2.urdf are refused when the file is validated, key frames faster than the joints can go when "
           "the arm service plans the move, naming the key frame and joint.")
    params = (Param("key_frames", "list", "the key frames", each="key frame", item=(
                  arm_angles("left"), arm_angles("right"),
                  Param("time", "float", "seconds from the previous key frame", 3.0, unit="s",
                        minimum=0.1, maximum=120.0))),
              Param("max_effort", "float", "effort cap per joint (0: each joint's limit)", 0.0, unit="Nm",
                    minimum=0.0, maximum=100.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = joint_trajectory_goal_t()
        elapsed = 0.0
        for frame in params["key_frames"]:
            elapsed += frame["time"]
            key = joint_key_frame_t()
            key.time_from_start = elapsed
            for side in ("left", "right"):
                if frame[side] is not None:   # 7 angles within the limits: validated
                    key.name += ARM_JOINTS[side]
                    key.position += frame[side]
            key.n = len(key.name)
            goal.key_frames.append(key)
        goal.n, goal.max_effort = len(goal.key_frames), params["max_effort"]
        return call(ctx, JOINT_TRAJECTORY, goal)[0]
