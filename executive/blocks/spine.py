"""spine: torso height."""
from __future__ import annotations

from typing import Any

from lcmtypes import spine_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from pr2_description import TORSO_JOINT
from rosco.channels import SPINE


@register
class Spine(Block):
    name = "spine"
    doc = "Raises or lowers the torso (it moves at 1.3 cm/s)."
    params = (Param("height", "float", "torso lift above its lowest", 15.0, unit="cm", joint=TORSO_JOINT),)

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = spine_goal_t()
        goal.height = params["height"]
        return call(ctx, SPINE, goal)[0]
