"""state_machine: a saved behavior embedded as one node; its outcomes are the child's.

The file is checked when the behavior is loaded (executive.behavior, executive.confine): it must
be inside the folders behaviors may reference, and a link that leads out is refused.
"""
from __future__ import annotations

from typing import Any

from executive.blocks import Block, BlockContext, register
from executive.params import Param


@register
class StateMachine(Block):
    name = "state_machine"
    doc = "Runs a saved behavior (a file, relative to this one) as one node; its outcomes are the child's."
    params = (Param("file", "str", "the behavior file to embed, relative to this behavior's file; inside "
                    "behaviors/, the library, a $ROSCO_BEHAVIOR_PATH folder or the top-level file's folder"),)

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        raise RuntimeError("the executive runs a state_machine's child machine itself")
