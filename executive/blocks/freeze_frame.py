"""freeze_frame: snapshots a moving frame (e.g. a gripper's) into a frame named after the node."""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.params import Param
from rosco.frames import FrameError

LOOKUP_TIMEOUT_S = 2.0


@register
class FreezeFrame(Block):
    name = "freeze_frame"
    doc = ("Copies where a frame is now (e.g. r_gripper_tool_frame) into a frame named after this node, "
           "held still in a parent frame: later motions can be relative to it.")
    makes_frame = True
    params = (Param("source", "frame", "the frame to freeze", "r_gripper_tool_frame"),
              Param("parent", "frame", "the frame the copy stays fixed in", "odom"))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        frames = ctx.services.frames
        if not frames.wait_for(params["parent"], params["source"], LOOKUP_TIMEOUT_S):
            try:
                frames.lookup(params["parent"], params["source"])
            except FrameError as err:
                return ctx.abort(str(err))
        pose = frames.lookup(params["parent"], params["source"])
        ctx.services.set_frame(ctx.name, params["parent"], pose)
        return "succeeded"
