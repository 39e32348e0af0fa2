"""The JSON Schema of behavior files (`rosco blocks --schema`), built from the block registry."""
from __future__ import annotations

from typing import Any

from executive.behavior import FORMAT
from executive.blocks import registry


def behavior_schema() -> dict[str, Any]:
    states: list[dict[str, Any]] = []
    for name, block in sorted(registry().items()):
        if name.startswith("test_"):
            continue
        entry: dict[str, Any] = {
            "type": "object", "additionalProperties": False, "required": ["block", "transitions"],
            "properties": {
                "block": {"const": name, "description": block.doc},
                "description": {"type": "string"},
                "params": {"type": "object", "additionalProperties": False,
                           "properties": {p.name: p.schema() for p in block.params},
                           "required": [p.name for p in block.params if p.required]},
                "transitions": {"type": "object", "additionalProperties": {"type": "string"},
                                "propertyNames": {"enum": list(block.all_outcomes())}},
            }}
        if block.container:
            entry["properties"]["machine"] = {"$ref": "#/$defs/machine"}
            entry["required"].append("machine")
        states.append(entry)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "ROSCo-LCM behavior",
        "type": "object",
        "required": ["format", "name", "start", "states"],
        "properties": {"format": {"const": FORMAT}, "name": {"type": "string"},
                       "description": {"type": "string"},
                       "start": {"type": "string"}, "outcomes": {"$ref": "#/$defs/outcomes"},
                       "states": {"$ref": "#/$defs/states"}},
        "$defs": {
            "outcomes": {"type": "array", "items": {"type": "string"}, "uniqueItems": True},
            "states": {"type": "object", "additionalProperties": {"oneOf": states}},
            "machine": {"type": "object", "required": ["start", "states"],
                        "properties": {"start": {"type": "string"}, "outcomes": {"$ref": "#/$defs/outcomes"},
                                       "states": {"$ref": "#/$defs/states"}}},
        },
    }
