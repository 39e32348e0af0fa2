"""position_priority: one straight-line gripper move that pushes through resistance."""
from __future__ import annotations

from typing import Any

from lcmtypes import position_priority_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import SIDE, call, pose_of, pose_params
from executive.params import Param
from rosco.channels import POSITION_PRIORITY


@register
class PositionPriority(Block):
    name = "position_priority"
    doc = ("Moves a gripper's tool frame in a straight line to a pose (a gripper frame gives a relative "
           "move), pushing through resistance and taking longer if needed; timed_out when it does not "
           "get there in time.")
    outcomes = ("timed_out",)
    params = (SIDE, *pose_params("task_frame", "the goal of the tool frame"),
              Param("speed", "float", "translational speed", 0.02, unit="m/s", minimum=0.001, maximum=0.5),
              Param("angular_speed", "float", "rotational speed", 9.0, unit="deg/s", minimum=0.5, maximum=90.0),
              Param("timeout", "float", "give up after", 20.0, unit="s", minimum=0.5, maximum=600.0),
              Param("max_effort", "float", "effort cap per joint (0: each joint's limit)", 0.0, unit="Nm",
                    minimum=0.0, maximum=30.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = position_priority_goal_t()
        goal.arm, goal.frame, goal.pose = params["side"], params["frame"], pose_of(params)
        goal.linear_speed, goal.angular_speed = params["speed"], params["angular_speed"]
        goal.timeout, goal.max_effort = params["timeout"], params["max_effort"]
        outcome, result = call(ctx, POSITION_PRIORITY, goal)
        # The service gives up at the timeout with its result (how long it tried): that is timed_out.
        if outcome == "aborted" and result is not None and result.duration >= goal.timeout:
            return "timed_out"
        return outcome
