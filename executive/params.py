"""Block parameters: declared once (type, unit, range, default), checked and converted once.

People write parameters in the units the thesis' interface used (degrees, cm); blocks get
SI values (radians, metres). A declaration is all the executive, the validator, the JSON
Schema and `rosco blocks` know about a parameter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

# unit written -> (SI unit, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "deg": ("rad", math.pi / 180.0), "cm": ("m", 0.01), "m": ("m", 1.0), "s": ("s", 1.0),
    "N": ("N", 1.0), "Nm": ("N m", 1.0), "m/s": ("m/s", 1.0), "deg/s": ("rad/s", math.pi / 180.0), "m/s2": ("m/s2", 1.0),
    "": ("", 1.0),
}
KINDS = ("float", "int", "bool", "str", "frame", "choice", "list")
REQUIRED = object()  # the default of a parameter that has none


class ParamError(ValueError):
    """A parameter value that does not fit its declaration; the message says what would."""


@dataclass(frozen=True)
class Param:
    """One declared parameter of a block."""

    name: str
    kind: str
    doc: str
    default: Any = REQUIRED
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    item: "tuple[Param, ...] | Param | None" = None   # list items: a Param (scalars) or fields

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def convert(self, value: Any) -> Any:
        """The value in SI units, or ParamError saying what is expected."""
        if self.kind == "list":
            if not isinstance(value, list):
                raise ParamError(f"must be a list, got {_describe(value)}")
            return [self._convert_item(v, i) for i, v in enumerate(value)]
        return _scalar(self, value)

    def _convert_item(self, value: Any, index: int) -> Any:
        if isinstance(self.item, Param):
            try:
                return self.item.convert(value)
            except ParamError as err:
                raise ParamError(f"item {index + 1}: {err}") from None
        if not isinstance(value, dict):
            raise ParamError(f"item {index + 1} must be a mapping with "
                             f"{', '.join(f.name for f in self.item)}, got {_describe(value)}")
        fields = {f.name: f for f in self.item}
        unknown = sorted(set(value) - set(fields))
        if unknown:
            raise ParamError(f"item {index + 1}: unknown field '{unknown[0]}'; "
                             f"the fields are {', '.join(fields)}")
        out = {}
        for name, spec in fields.items():
            if name not in value:
                if spec.required:
                    raise ParamError(f"item {index + 1}: missing field '{name}' ({spec.doc})")
                out[name] = spec.default_si()
                continue
            try:
                out[name] = spec.convert(value[name])
            except ParamError as err:
                raise ParamError(f"item {index + 1}, field '{name}': {err}") from None
        return out

    def default_si(self) -> Any:
        if self.required:
            raise ParamError(f"'{self.name}' has no default")
        return None if self.default is None else self.convert(self.default)

    def schema(self) -> dict[str, Any]:
        """JSON Schema of what a person writes (in the declared unit)."""
        if self.kind == "list":
            items = self.item.schema() if isinstance(self.item, Param) else {
                "type": "object", "additionalProperties": False,
                "properties": {f.name: f.schema() for f in self.item},
                "required": [f.name for f in self.item if f.required]}
            out: dict[str, Any] = {"type": "array", "items": items}
        elif self.kind in ("float", "int"):
            out = {"type": "number" if self.kind == "float" else "integer"}
            if self.minimum is not None:
                out["minimum"] = self.minimum
            if self.maximum is not None:
                out["maximum"] = self.maximum
        elif self.kind == "bool":
            out = {"type": "boolean"}
        elif self.kind == "choice":
            out = {"enum": list(self.choices)}
        else:
            out = {"type": "string"}
        out["description"] = f"{self.doc}{f' ({self.unit})' if self.unit else ''}"
        if not self.required:
            out["default"] = self.default
        return out

    def describe(self) -> str:
        bits = [self.kind + (f" [{self.unit}]" if self.unit else "")]
        if self.minimum is not None or self.maximum is not None:
            bits.append(f"{_num(self.minimum)}..{_num(self.maximum)}")
        if self.choices:
            bits.append("|".join(self.choices))
        bits.append("required" if self.required else f"default {self.default!r}")
        return ", ".join(bits)


def _num(value: float | None) -> str:
    return "" if value is None else f"{value:g}"


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return f"{str(value).lower()}"
    if isinstance(value, (dict, list)):
        return "a mapping" if isinstance(value, dict) else "a list"
    return repr(value)


def _scalar(param: Param, value: Any) -> Any:
    kind = param.kind
    if kind in ("float", "int"):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParamError(f"must be a number{f' in {param.unit}' if param.unit else ''}, got {_describe(value)}")
        if kind == "int" and int(value) != value:
            raise ParamError(f"must be a whole number, got {value!r}")
        if param.minimum is not None and value < param.minimum or param.maximum is not None and value > param.maximum:
            raise ParamError(f"must be between {_num(param.minimum) or '-inf'} and {_num(param.maximum) or 'inf'}"
                             f"{f' {param.unit}' if param.unit else ''}, got {value:g}")
        return int(value) if kind == "int" else float(value) * UNITS[param.unit][1]
    if kind == "bool":
        if not isinstance(value, bool):
            raise ParamError(f"must be true or false, got {_describe(value)}")
        return value
    if kind == "choice":
        if value not in param.choices:
            raise ParamError(f"must be one of {', '.join(param.choices)}, got {_describe(value)}")
        return value
    if kind in ("str", "frame"):
        if not isinstance(value, str) or (kind == "frame" and not value.strip()):
            raise ParamError(f"must be {'a frame name' if kind == 'frame' else 'text'}, got {_describe(value)}")
        return value
    raise ParamError(f"unknown parameter kind {kind!r}")
