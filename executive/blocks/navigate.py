"""navigate: the base around obstacles to a pose in any frame (the arms must be tucked)."""
from __future__ import annotations

from typing import Any

from lcmtypes import navigate_goal_t, pose_t
from scipy.spatial.transform import Rotation

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call
from executive.params import Param
from rosco.channels import NAVIGATE


def base_params(frame_default: str) -> tuple[Param, ...]:
    return (Param("frame", "frame", "the frame the goal is given in", frame_default),
            Param("x", "float", "goal x", 0.0, unit="m", minimum=-50.0, maximum=50.0),
            Param("y", "float", "goal y", 0.0, unit="m", minimum=-50.0, maximum=50.0),
            Param("yaw", "float", "goal heading", 0.0, unit="deg", minimum=-360.0, maximum=360.0))


def base_goal(params: dict[str, Any]) -> navigate_goal_t:
    goal = navigate_goal_t()
    goal.frame = params["frame"]
    goal.pose = pose_t()
    goal.pose.position = [params["x"], params["y"], 0.0]
    goal.pose.orientation = list(Rotation.from_euler("z", params["yaw"]).as_quat())
    return goal


@register
class Navigate(Block):
    name = "navigate"
    doc = "Drives the base around obstacles to a pose (x, y, heading) in any frame; the arms must be tucked."
    params = base_params("map")

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        return call(ctx, NAVIGATE, base_goal(params))[0]
