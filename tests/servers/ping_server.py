"""A ping action server for the action tests: its payload says how the goal should end.

"abort" aborts, "reject" is rejected at arrival, anything else succeeds after
`hold_s` seconds (preemptible). Every goal it runs is printed as `RUN <id>`, so a
test can tell which process ran which goal.
"""
from __future__ import annotations

import os
import sys

from lcmtypes import ping_feedback_t, ping_goal_t, ping_result_t

from rosco.actions import ActionServer, ServerGoalHandle
from rosco.channels import PING
from rosco.process import ProcessContext


def main() -> None:
    policy = sys.argv[1] if len(sys.argv) > 1 else "parallel"
    ctx = ProcessContext("ping_server")

    def validate(goal: ping_goal_t) -> str | None:
        return "payload asks to be rejected" if goal.payload == "reject" else None

    def execute(handle: ServerGoalHandle) -> ping_result_t | None:
        print(f"RUN {handle.id}", flush=True)
        if handle.goal.payload == "abort":
            handle.abort(text="payload asks to abort")
            return None
        start = ctx.clock.now()
        while ctx.clock.now() - start < handle.goal.hold_s:
            if not ctx.clock.sleep(0.02, handle.cancel_requested):
                handle.preempted(text="stopped on request")
                return None
            feedback = ping_feedback_t()
            feedback.elapsed_s = ctx.clock.now() - start
            handle.publish_feedback(feedback)
        result = ping_result_t()
        result.payload, result.server_name, result.pid = handle.goal.payload, "ping_server", os.getpid()
        return result

    server = ActionServer(ctx.bus, ctx.clock, PING, execute, validate=validate, policy=policy).start()
    print("READY", flush=True)
    ctx.spin()
    server.close()
    ctx.close()


if __name__ == "__main__":
    main()
