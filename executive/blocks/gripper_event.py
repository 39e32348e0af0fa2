"""gripper_event: runs its child machine and stops it when the gripper senses an event."""
from __future__ import annotations

from typing import Any

from lcmtypes import gripper_event_t, gripper_wait_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import SIDE, call
from executive.params import Param
from rosco.channels import GRIPPER_WAIT_FOR_EVENT

EVENT = Param("event", "choice", "an event to wait for", choices=("contact", "bump", "slip"))


@register
class GripperEvent(Block):
    name = "gripper_event"
    doc = ("Container: runs its child machine and stops it when the gripper senses one of `events` "
           "(finger pressure contact, a bump in the accelerometer, slip while holding): outcome "
           "detected_event; if the child ends first, its outcome is the container's.")
    container = True
    outcomes = ("detected_event",)
    params = (SIDE,
              Param("events", "list", "which events end the child", ["bump"], item=EVENT),
              Param("contact_threshold", "float", "pad force above baseline (0: the service's default)", 0.0,
                    unit="N", minimum=0.0, maximum=100.0),
              Param("bump_threshold", "float", "high-passed acceleration (0: default)", 0.0, unit="m/s2",
                    minimum=0.0, maximum=100.0),
              Param("slip_threshold", "float", "fraction of the grip's pressure pattern (0: default)", 0.0,
                    minimum=0.0, maximum=1.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        goal = gripper_wait_goal_t()
        goal.side = params["side"]
        goal.contact, goal.bump, goal.slip = (kind in params["events"] for kind in ("contact", "bump", "slip"))
        goal.contact_threshold = params["contact_threshold"]
        goal.bump_threshold, goal.slip_threshold = params["bump_threshold"], params["slip_threshold"]
        goal.timeout_s = 0.0  # until the child ends and this node is cancelled
        outcome, result = call(ctx, GRIPPER_WAIT_FOR_EVENT, goal)
        if outcome == "succeeded" and result is not None and result.detected:
            ctx.report(event_reading(result.event))
            return "detected_event"
        return outcome if outcome != "succeeded" else ctx.abort("the gripper's wait ended without an event")


UNITS = {"contact": "N", "bump": "m/s2", "slip": "of the grip"}


def event_reading(event: gripper_event_t) -> str:
    """"bump 35.2 m/s2 > 30 on the right gripper": what the detector read against its threshold."""
    where = f" ({event.finger.replace('_', ' ')})" if event.finger else ""
    if event.kind == "slip":
        return (f"slip {event.magnitude:.0%} {UNITS['slip']} > {event.threshold:.0%} on the {event.side} "
                f"gripper{where}")
    unit = UNITS.get(event.kind, "")
    return f"{event.kind} {event.magnitude:.1f} {unit} > {event.threshold:g} on the {event.side} gripper{where}"
