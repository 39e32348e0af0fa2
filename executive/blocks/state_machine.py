"""state_machine: a saved behavior embedded as one node; its outcomes are the child's."""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.params import Param


@register
class StateMachine(Block):
    name = "state_machine"
    doc = "Runs a saved behavior (a file, relative to this one) as one node; its outcomes are the child's."
    params = (Param("file", "str", "the behavior file to embed, relative to this behavior's file"),)

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        raise RuntimeError("the executive runs a state_machine's child machine itself")
