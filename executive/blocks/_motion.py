"""Shared by the robot blocks: pose parameters, goal calls, and how an action's end maps to an outcome."""
from __future__ import annotations

from typing import Any

from lcmtypes import pose_t
from scipy.spatial.transform import Rotation

from executive.blocks import BlockContext
from executive.params import Param
from rosco.actions import GoalStatus
from rosco.actions.client import ActionServerUnavailable
from rosco.channels import ActionSpec

SIDE = Param("side", "choice", "which gripper/arm", "right", choices=("left", "right"))


def pose_params(frame_default: str, what: str) -> tuple[Param, ...]:
    """x, y, z (m) and roll, pitch, yaw (deg) of `what` in `frame`."""
    return (Param("frame", "frame", f"the frame {what} is given in", frame_default),
            Param("x", "float", f"{what}: x", 0.0, unit="m", minimum=-20.0, maximum=20.0),
            Param("y", "float", f"{what}: y", 0.0, unit="m", minimum=-20.0, maximum=20.0),
            Param("z", "float", f"{what}: z", 0.0, unit="m", minimum=-5.0, maximum=5.0),
            Param("roll", "float", f"{what}: roll", 0.0, unit="deg", minimum=-180.0, maximum=180.0),
            Param("pitch", "float", f"{what}: pitch", 0.0, unit="deg", minimum=-180.0, maximum=180.0),
            Param("yaw", "float", f"{what}: yaw", 0.0, unit="deg", minimum=-180.0, maximum=180.0))


def pose_of(values: dict[str, Any]) -> pose_t:
    pose = pose_t()
    pose.position = [values["x"], values["y"], values["z"]]
    pose.orientation = list(Rotation.from_euler("xyz", [values["roll"], values["pitch"], values["yaw"]]).as_quat())
    return pose


def call(ctx: BlockContext, spec: ActionSpec, goal: Any, timeout: float | None = None) -> tuple[str, Any]:
    """Runs a goal for the node: ("succeeded"|"aborted"|"preempted"|"timed_out", result)."""
    try:
        handle, timed_out = ctx.services.call(spec, goal, ctx.cancelled, timeout=timeout)
    except ActionServerUnavailable as err:
        return ctx.abort(str(err)), None
    if timed_out:
        ctx.reason.append(f"{spec.name} took longer than {timeout:g} s")
        return "timed_out", handle.result
    if handle.status is GoalStatus.SUCCEEDED:
        return "succeeded", handle.result
    if ctx.cancelled.is_set() or handle.status in (GoalStatus.PREEMPTED, GoalStatus.RECALLED):
        return "preempted", handle.result
    what = handle.status.name.lower() if handle.status is not None else "no answer"
    return ctx.abort(f"{spec.name} {what}: {handle.text}" if handle.text else f"{spec.name} {what}"), handle.result
