"""velocity_priority: Cartesian waypoints for one or both grippers on a strict schedule."""
from __future__ import annotations

import math
from typing import Any

from lcmtypes import arm_waypoints_result_t, arm_waypoints_t, cartesian_waypoint_t, velocity_priority_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import call, pose_of
from executive.params import Param
from rosco.channels import VELOCITY_PRIORITY


@register
class VelocityPriority(Block):
    name = "velocity_priority"
    doc = ("Moves one or both grippers through poses in a frame (e.g. the task frame), each reached `time` "
           "seconds after the previous one of the same arm. A waypoint the gripper does not come within "
           "tolerance of around its time is skipped, and a skipped waypoint aborts the node (something "
           "blocked the arm, or the pose is out of reach) unless `allow_skipped` accepts it; the outcome "
           "says which were skipped. Compliant (bounded effort): for contact motions on drawers and switches.")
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
                    unit="Nm", minimum=0.0, maximum=30.0),
              Param("allow_skipped", "int", "skipped waypoints per arm that still let the node succeed", 0,
                    minimum=0, maximum=100))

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
        if outcome != "succeeded" or result is None:
            return outcome
        too_many = False
        for arm in result.arms:
            ctx.report(waypoints_summary(arm, len(arms[arm.arm].waypoints)))
            too_many |= arm.n_skipped > params["allow_skipped"]
        if too_many:
            return ctx.abort(f"allow_skipped is {params['allow_skipped']}: something blocked the arm, "
                             "or a waypoint is out of its reach")
        return outcome


def waypoints_summary(arm: arm_waypoints_result_t, total: int) -> str:
    """"right arm skipped waypoint 4 of 4, ended 2.1 cm and 2.6 deg from the last" (1-based, as the user counts)."""
    if not arm.n_skipped:
        return (f"{arm.arm} arm reached all {total} waypoints, ended {arm.position_error * 100:.1f} cm and "
                f"{math.degrees(arm.angle_error):.1f} deg from the last")
    which = ", ".join(str(i + 1) for i in arm.skipped)
    return (f"{arm.arm} arm skipped waypoint{'s' if arm.n_skipped > 1 else ''} {which} of {total}, ended "
            f"{arm.position_error * 100:.1f} cm and {math.degrees(arm.angle_error):.1f} deg from the last")
