"""trigger: waits until a trigger signal arrives (`rosco trigger [NAME]`)."""
from __future__ import annotations

import threading
from typing import Any

from lcmtypes import trigger_t

from executive.blocks import Block, BlockContext, register
from executive.params import Param

TRIGGER_CHANNEL = "executive/trigger"


@register
class Trigger(Block):
    name = "trigger"
    doc = "Waits until a trigger signal arrives (`rosco trigger [NAME]`), or times out."
    outcomes = ("timed_out",)
    params = (Param("name", "str", "which trigger to wait for (empty: any)", ""),
              Param("timeout", "float", "how long to wait (0: for ever)", 0.0, unit="s", minimum=0.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        fired = threading.Event()

        def on_trigger(msg: trigger_t) -> None:
            if not params["name"] or not msg.name or msg.name == params["name"]:
                fired.set()

        bus = ctx.services.bus
        sub = bus.subscribe(TRIGGER_CHANNEL, trigger_t, on_trigger)
        try:
            clock, start = ctx.services.clock, ctx.services.clock.now()
            while not fired.is_set():
                if ctx.cancelled.is_set():
                    return "preempted"
                if params["timeout"] and clock.now() - start >= params["timeout"]:
                    return "timed_out"
                fired.wait(0.02)
            return "succeeded"
        finally:
            bus.unsubscribe(sub)
