"""tuck: tucks or untucks each arm (the PR2 presets, the other arm out of the way first)."""
from __future__ import annotations

from typing import Any

from lcmtypes import tuck_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from pr2_description import TUCK_PRESETS
from rosco.channels import TUCK


@register
class Tuck(Block):
    name = "tuck"
    doc = "Tucks (true) or untucks (false) each arm; aborts with a reason if an arm is stuck."
    params = (Param("left", "bool", "tuck the left arm", True), Param("right", "bool", "tuck the right arm", True))
    poses = {"left: true": TUCK_PRESETS["l_arm_tucked"], "left: false": TUCK_PRESETS["l_arm_untucked"],
             "right: true": TUCK_PRESETS["r_arm_tucked"], "right: false": TUCK_PRESETS["r_arm_untucked"]}

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = tuck_goal_t()
        goal.tuck_left, goal.tuck_right = params["left"], params["right"]
        return call(ctx, TUCK, goal)[0]
