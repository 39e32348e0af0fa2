"""move_head: key frames of head pan and tilt."""
from __future__ import annotations

from typing import Any

from lcmtypes import head_key_frame_t, move_head_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from pr2_description import HEAD_JOINTS
from rosco.channels import MOVE_HEAD


@register
class MoveHead(Block):
    name = "move_head"
    doc = "Moves the head through pan/tilt key frames (degrees; positive tilt looks down)."
    params = (Param("key_frames", "list", "the key frames", each="key frame", item=(
                  Param("pan", "float", "pan, left positive", 0.0, unit="deg", joint=HEAD_JOINTS[0]),
                  Param("tilt", "float", "tilt, down positive", 0.0, unit="deg", joint=HEAD_JOINTS[1]),
                  Param("time", "float", "seconds from the previous key frame", 1.0, unit="s",
                        minimum=0.1, maximum=60.0))),)

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = move_head_goal_t()
        elapsed = 0.0
        for frame in params["key_frames"]:
            elapsed += frame["time"]
            key = head_key_frame_t()
            key.time_from_start, key.pan, key.tilt = elapsed, frame["pan"], frame["tilt"]
            goal.key_frames.append(key)
        goal.n = len(goal.key_frames)
        return call(ctx, MOVE_HEAD, goal)[0]
