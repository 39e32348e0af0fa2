"""sleep: waits, on the sim clock."""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.params import Param


@register
class Sleep(Block):
    name = "sleep"
    doc = "Waits for a while (sim time)."
    params = (Param("seconds", "float", "how long to wait", 3.0, unit="s", minimum=0.0, maximum=3600.0),)

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        return "succeeded" if ctx.sleep(params["seconds"]) else "preempted"
