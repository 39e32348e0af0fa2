"""navigate_refined: a direct, odometry-only base move to a nearby pose, for the last centimetres."""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.blocks.navigate import base_goal, base_params
from executive.params import Param
from rosco.channels import NAVIGATE_REFINED


@register
class NavigateRefined(Block):
    name = "navigate_refined"
    doc = ("Moves the base straight to a nearby pose using odometry only, ignoring obstacles: for the "
           "last centimetres (dangerous over longer moves).")
    outcomes = ("timed_out",)
    params = (*base_params("base_footprint"),
              Param("timeout", "float", "give up after", 30.0, unit="s", minimum=1.0, maximum=120.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        return call(ctx, NAVIGATE_REFINED, base_goal(params), timeout=params["timeout"])[0]
