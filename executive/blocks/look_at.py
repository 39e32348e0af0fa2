"""look_at: points the head camera at a frame or a point in it."""
from __future__ import annotations

from typing import Any

from lcmtypes import look_at_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from rosco.channels import LOOK_AT


@register
class LookAt(Block):
    name = "look_at"
    doc = "Points the head camera at a frame's origin, or at a point given in that frame."
    params = (Param("frame", "frame", "the frame to look at", "task_frame"),
              Param("x", "float", "point in the frame: x", 0.0, unit="m", minimum=-20.0, maximum=20.0),
              Param("y", "float", "point in the frame: y", 0.0, unit="m", minimum=-20.0, maximum=20.0),
              Param("z", "float", "point in the frame: z", 0.0, unit="m", minimum=-5.0, maximum=5.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = look_at_goal_t()
        goal.frame, goal.point = params["frame"], [params["x"], params["y"], params["z"]]
        return call(ctx, LOOK_AT, goal)[0]
