"""The diagnostics process: a `ping` action server, so anyone can check the bus end to end.

`rosco ping` (and `rosco demo`) send a goal and get back who answered and when:
proof that the bus, the action layer and this process are alive. A goal with
`hold_s` works that long (on the clock, with feedback, preemptible) first.
"""
from __future__ import annotations

import os

from lcmtypes import ping_feedback_t, ping_goal_t, ping_result_t

from rosco.actions import ActionServer, ServerGoalHandle
from rosco.channels import PING
from rosco.process import ProcessContext

FEEDBACK_PERIOD_S = 0.1


def validate(goal: ping_goal_t) -> str | None:
    if goal.hold_s < 0:
        return f"hold_s must be >= 0 seconds, got {goal.hold_s}"
    return None


def make_execute(ctx: ProcessContext):
    def execute(handle: ServerGoalHandle) -> ping_result_t | None:
        start = ctx.clock.now()
        while ctx.clock.now() - start < handle.goal.hold_s:
            if handle.cancel_requested.is_set():
                handle.preempted(text="ping cancelled")
                return None
            remaining = handle.goal.hold_s - (ctx.clock.now() - start)
            ctx.clock.sleep(min(FEEDBACK_PERIOD_S, max(remaining, 0.0)), handle.cancel_requested)
            feedback = ping_feedback_t()
            feedback.elapsed_s = ctx.clock.now() - start
            handle.publish_feedback(feedback)
        result = ping_result_t()
        result.payload, result.server_name, result.pid = handle.goal.payload, ctx.name, os.getpid()
        result.server_utime = ctx.clock.now_utime()
        return result
    return execute


def main() -> None:
    ctx = ProcessContext("diagnostics")
    server = ActionServer(ctx.bus, ctx.clock, PING, make_execute(ctx), validate=validate,
                          policy="parallel").start()
    ctx.log.info("serving action '%s' on %s", PING.name, ctx.bus.url)
    ctx.spin()
    server.close()
    ctx.close()


if __name__ == "__main__":
    main()
