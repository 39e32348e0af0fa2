"""detect_face: finds a face and makes a frame named after the node at it."""
from __future__ import annotations

from typing import Any

from lcmtypes import detect_face_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from rosco.channels import DETECT_FACE
from rosco.frames import Transform


@register
class DetectFace(Block):
    name = "detect_face"
    doc = "Looks for a face with the head camera and makes a frame named after this node at it."
    makes_frame = True
    outcomes = ("timed_out",)
    params = (Param("orientation_frame", "frame", "the frame whose orientation the face frame takes",
                    "base_footprint"),
              Param("timeout", "float", "how long to look", 120.0, unit="s", minimum=0.5, maximum=3600.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = detect_face_goal_t()
        goal.frame_name, goal.orientation_frame = ctx.name, params["orientation_frame"]
        goal.timeout_s = params["timeout"]
        outcome, result = call(ctx, DETECT_FACE, goal, timeout=params["timeout"] + 5.0)
        if outcome != "succeeded":
            return outcome
        if not result.found:
            ctx.reason.append(f"no face seen within {params['timeout']:g} s")
            return "timed_out"
        ctx.services.set_frame(ctx.name, result.header.frame_id,
                               Transform.from_xyz_quat(result.pose.position, result.pose.orientation))
        return "succeeded"
