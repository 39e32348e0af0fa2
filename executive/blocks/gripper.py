"""gripper: opens or closes to a width with a maximum effort; closing on an object succeeds."""
from __future__ import annotations

from typing import Any

from lcmtypes import gripper_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import SIDE, call
from executive.params import Param
from rosco.channels import GRIPPER


@register
class Gripper(Block):
    name = "gripper"
    doc = "Opens or closes a gripper to a width (cm) with a maximum effort; closing on an object succeeds."
    params = (SIDE,
              Param("opening", "float", "width between the fingertips", 8.0, unit="cm", minimum=0.0, maximum=9.0),
              Param("effort", "float", "maximum squeeze", 50.0, unit="N", minimum=1.0, maximum=100.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = gripper_goal_t()
        goal.side, goal.gap, goal.max_effort = params["side"], params["opening"], params["effort"]
        outcome, result = call(ctx, GRIPPER, goal)
        if outcome == "succeeded" and result is not None and result.holding:
            ctx.log.info("%s: holding something %.1f cm wide", ctx.path, 100 * result.gap)
        return outcome
