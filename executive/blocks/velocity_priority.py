"""velocity_priority: Cartesian waypoints for one or both grippers on a strict schedule."""
from __future__ import annotations

from typing import Any

from lcmtypes import arm_waypoints_t, cartesian_waypoint_t, velocity_priority_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call, pose_of
from executive.params import Param
from rosco.channels import VELOCITY_PRIORITY


@register
class VelocityPriority(Block):
    name = "velocity_priority"
    doc = ("Moves one or both grippers through poses in a frame (e.g. the task frame), each reached `time` "
           "seconds after the previous one of the same arm; points it cannot reach in time are skipped. "
           "Compliant (bounded effort): for contact motions on drawers and switches.")
    params = (Param("frame", "frame", "the frame of every waypoint", "task_frame"),
              Param("waypoints", "list", "the tool-frame poses", each="waypoint", item=(
                  Param("arm", "choice", "which gripper", "right", choices=("left", "right")),
                  *(Param(axis, "float", f"position {axis}", 0.0, unit="m", minimum=-5.0, maximum=5.0)
                    for axis in "xyz"),
                  *(Param(angle, "float", angle, 0.0, unit="deg", minimum=-180.0, maximum=180.0)
                    for angle in ("roll", "pitch", "yaw")),
                  Param("time", "float", "seconds from this arm's previous waypoint", 0.5, unit="s",
                        minimum=0.05, maximum=60.0))),
              Param("max_effort", "float", "effort cap per joint (0: the service's compliant default)", 0.0,
                    unit="Nm", minimum=0.0, maximum=30.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = velocity_priority_goal_t()
        goal.frame, goal.max_effort = params["frame"], params["max_effort"]
        arms: dict[str, arm_waypoints_t] = {}
        elapsed: dict[str, float] = {}
        for point in params["waypoints"]:
            arm = arms.setdefault(point["arm"], arm_waypoints_t())
            arm.arm = point["arm"]
            elapsed[point["arm"]] = elapsed.get(point["arm"], 0.0) + point["time"]
            waypoint = cartesian_waypoint_t()
            waypoint.time_from_start, waypoint.pose = elapsed[point["arm"]], pose_of(point)
            arm.waypoints.append(waypoint)
            arm.n = len(arm.waypoints)
        goal.arms, goal.n = list(arms.values()), len(arms)
        outcome, result = call(ctx, VELOCITY_PRIORITY, goal)
        if result is not None:
            for arm in result.arms:
                if arm.n_skipped:
                    ctx.log.info("%s: %s arm skipped waypoints %s", ctx.path, arm.arm, list(arm.skipped))
        return outcome
