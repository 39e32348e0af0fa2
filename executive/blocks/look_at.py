"""look_at: points the head camera at a frame or a point in it; a frame that hangs from a tag
(the deployment's task frame) has its tag looked at again once the head is there."""
from __future__ import annotations

import re
from typing import Any

from lcmtypes import look_at_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from rosco.actions.client import ActionServerUnavailable
from rosco.channels import LOOK_AT

TAG_FRAME = re.compile(r"^tag_(\d+)$")


@register
class LookAt(Block):
    name = "look_at"
    doc = ("Points the head camera at a frame's origin, or at a point given in that frame. A frame on a tag "
           "(the task frame) is then seen anew: the tag's pose is refreshed from this view.")
    params = (Param("frame", "frame", "the frame to look at", "task_frame"),
              Param("x", "float", "point in the frame: x", 0.0, unit="m", minimum=-20.0, maximum=20.0),
              Param("y", "float", "point in the frame: y", 0.0, unit="m", minimum=-20.0, maximum=20.0),
              Param("z", "float", "point in the frame: z", 0.0, unit="m", minimum=-5.0, maximum=5.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = look_at_goal_t()
        goal.frame, goal.point = params["frame"], [params["x"], params["y"], params["z"]]
        outcome = call(ctx, LOOK_AT, goal)[0]
        tag = tag_of(ctx, params["frame"])
        if outcome != "succeeded" or tag is None:
            return outcome
        # The tag was last seen from wherever the run started: since then the base has driven,
        # and its odometry drifted (6 cm after a 2 m drive, measured on 2026-12-20). Up close and
        # facing it, one look puts the frame back on the device.
        try:
            seen = ctx.services.refresh_tag(tag, ctx.cancelled)
        except ActionServerUnavailable as err:
            return ctx.abort(str(err))
        if ctx.cancelled.is_set():
            return "preempted"
        ctx.report(f"tag {tag} seen again from here" if seen else f"tag {tag} not in view: its last pose is kept")
        return outcome


def tag_of(ctx: BlockContext, frame: str) -> int | None:
    """The id of the tag `frame` is, or hangs from as a named frame (task_frame -> tag_3)."""
    found = TAG_FRAME.match(frame)
    if found is None:
        named = ctx.services.named_frame(frame)
        found = TAG_FRAME.match(named[0]) if named is not None else None
    return int(found.group(1)) if found else None
