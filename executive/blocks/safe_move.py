"""safe_move: to joint angles, avoiding collisions with the robot itself and the sensed scene."""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.blocks.joint_sequence import arm_angles
from executive.params import Param
from lcmtypes import safe_move_goal_t
from pr2_description import ARM_JOINTS
from rosco.channels import SAFE_MOVE


@register
class SafeMove(Block):
    name = "safe_move"
    doc = ("Moves one or both arms to joint angles (degrees) on a collision-free path; fails if it starts "
           "in contact or the goal collides.")
    params = (arm_angles("left"), arm_angles("right"),
              Param("duration", "float", "seconds for the move (0: from the velocity limits)", 0.0, unit="s",
                    minimum=0.0, maximum=120.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = safe_move_goal_t()
        for side in ("left", "right"):
            if params[side] is not None:   # 7 angles within the limits: validated
                goal.name += ARM_JOINTS[side]
                goal.position += params[side]
        if not goal.name:
            return ctx.abort("give angles for the left arm, the right arm or both")
        goal.n, goal.duration = len(goal.name), params["duration"]
        return call(ctx, SAFE_MOVE, goal)[0]
