"""Block parameters: declared once (type, unit, range, default), checked and converted once.

People write parameters in the units the thesis' interface used (degrees, cm); blocks get
SI values (radians, metres). A declaration is all the executive knows about a parameter, as
BehaviorTree.CPP's static ports are: it yields the pydantic field that validates what people
write (executive.schema builds each block's model from them, and the JSON Schema from the
models), the words of its problems (with the unit, the range and what to write), and the
conversion to SI. Joint angles and the torso height take their ranges from pr2.urdf (`joint`
for one joint, kind "joints" for one angle per joint), in the unit people write.
"""
from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, Field, ValidationError, WrapValidator, create_model
from pydantic.fields import FieldInfo

from pr2_description import ARM_JOINTS, joint_limits
from rosco.schema import FiniteFloat, StrictModel

# unit written -> (SI unit, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "deg": ("rad", math.pi / 180.0), "cm": ("m", 0.01), "m": ("m", 1.0), "s": ("s", 1.0),
    "N": ("N", 1.0), "Nm": ("N m", 1.0), "m/s": ("m/s", 1.0), "deg/s": ("rad/s", math.pi / 180.0), "m/s2": ("m/s2", 1.0),
    "": ("", 1.0),
}
KINDS = ("float", "int", "bool", "str", "frame", "choice", "list", "joints")
REQUIRED = object()  # the default of a parameter that has none
URDF_DIGITS = 2      # a joint's limits in deg / cm to 0.01, rounded inward: the arm service refuses what is out


@dataclass(frozen=True)
class Param:
    """One declared parameter of a block (or a field of a list's items)."""

    name: str
    kind: str
    doc: str
    default: Any = REQUIRED
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    item: tuple[Param, ...] | Param | None = None   # list items: a Param (scalars) or fields
    each: str = ""                  # a list of mappings: what one item is called ("key frame")
    joint: str = ""                 # a number whose range is this joint's limits in pr2.urdf
    joints: tuple[str, ...] = ()    # kind "joints": one angle per joint, each within its limits

    def __post_init__(self) -> None:
        if self.kind not in KINDS or self.unit not in UNITS:
            raise ValueError(f"parameter {self.name!r}: unknown kind {self.kind!r} or unit {self.unit!r}")
        if self.joint:
            if self.minimum is not None or self.maximum is not None:
                raise ValueError(f"parameter {self.name!r}: the range of a joint is its URDF limits")
            limits = joint_limits()[self.joint]
            object.__setattr__(self, "minimum", _in_unit(limits.lower, self.unit, math.ceil))
            object.__setattr__(self, "maximum", _in_unit(limits.upper, self.unit, math.floor))

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def description(self) -> str:
        return f"{self.doc} ({self.unit})" if self.unit else self.doc

    def field(self, owner: str) -> tuple[Any, FieldInfo]:
        """The pydantic field of what a person writes; `owner` names the models of list items."""
        return self.annotation(owner), Field(... if self.required else self.default, title=self.name,
                                             description=self.description)

    def annotation(self, owner: str) -> Any:
        """The value's type with the constraints the JSON Schema shows, and this Param's words."""
        if self.kind in ("float", "int"):
            base: Any = Annotated[FiniteFloat if self.kind == "float" else int,
                                  Field(ge=self.minimum, le=self.maximum)]
        elif self.kind == "bool":
            base = bool
        elif self.kind == "str":
            base = str
        elif self.kind == "frame":
            base = Annotated[str, Field(pattern=r"\S")]
        elif self.kind == "choice":
            base = Literal[self.choices]
        elif self.kind == "joints":
            angles = tuple(Annotated[p.annotation(owner), Field(description=p.description)]
                           for p in (Param(j, "float", j, unit=self.unit, joint=j) for j in self.joints))
            base = Annotated[tuple[angles], Field(strict=False)]   # a YAML list; the angles stay strict
        elif isinstance(self.item, Param):
            base = list[self.item.annotation(owner)]
        else:
            base = list[self.item_model(owner)]
        return Annotated[base, WrapValidator(self._in_words)]

    def item_model(self, owner: str) -> type[BaseModel]:
        """The model of one item of a list of mappings (a key frame, a waypoint)."""
        name = f"{owner}{camel_case(self.name)}Item"
        return create_model(name, __base__=StrictModel, __doc__=f"One of {self.doc}.",
                            **{f.name: f.field(name) for f in self.item})

    def to_si(self, value: Any) -> Any:
        """A validated value (as written, or the default) in SI units."""
        if value is None:
            return None
        if self.kind in ("float", "joints"):
            factor = UNITS[self.unit][1]
            return [v * factor for v in value] if self.kind == "joints" else float(value) * factor
        if self.kind != "list":
            return value
        if isinstance(self.item, Param):
            return [self.item.to_si(v) for v in value]
        return [{f.name: f.to_si(getattr(v, f.name)) for f in self.item} for v in value]

    def describe(self) -> str:
        """Its type, unit, range, choices and default, as `rosco blocks` shows them."""
        if self.required:
            given = "required"
        else:
            given = "optional" if self.default is None else f"default {yaml_text(self.default)}"
        return f"{self.type_text()}, {given}"

    def type_text(self) -> str:
        """What a value must be: kind, unit, range, choices ("float [s], 0..3600")."""
        unit = f" [{self.unit}]" if self.unit else ""
        if self.kind == "joints":
            bits = [f"{len(self.joints)} angles{unit}, {self.joints[0]} .. {self.joints[-1]}, each within its "
                    "pr2.urdf limits"]
        elif isinstance(self.item, tuple):
            bits = [f"list of {self.each or 'item'}s"]
        elif isinstance(self.item, Param):
            bits = [f"list of {self.item.type_text()}"]
        else:
            bits = [self.kind + unit]
        if self.minimum is not None or self.maximum is not None:
            bits.append(f"{_num(self.minimum)}..{_num(self.maximum)}")
        if self.joint:
            bits.append(f"pr2.urdf limits of {self.joint}")
        if self.choices:
            bits.append("|".join(self.choices))
        return ", ".join(bits)

    # --- the words of a problem --------------------------------------------------------------

    def _in_words(self, value: Any, handler: Any) -> Any:
        """pydantic's check, its problems said in this parameter's terms (unit, range, names)."""
        try:
            return handler(value)
        except ValidationError as err:
            errors = err.errors(include_url=False)
            if self.kind == "joints" and any(e["type"] == "missing" for e in errors):   # too few angles
                raise ValueError(self.problem(value)) from None
            if all(not e["loc"] for e in errors):
                raise ValueError(self.problem(value)) from None
            if self.kind != "list" or isinstance(self.item, Param):
                raise
            raise reworded(err, self._item_problem) from None

    def problem(self, value: Any) -> str:
        """What is wrong with `value` itself, and what to write instead."""
        unit, in_unit = (f" {self.unit}", f" in {self.unit}") if self.unit else ("", "")
        if self.kind in ("float", "int"):
            number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not number or (self.kind == "int" and isinstance(value, float)):
                return f"must be {'a number' if self.kind == 'float' else 'a whole number'}{in_unit}, got " \
                       f"{as_written(value)}"
            unbounded = self.minimum is None and self.maximum is None
            if isinstance(value, float) and not math.isfinite(value) or unbounded:
                return f"must be a finite number{in_unit}, got {as_written(value)}"
            if self.joint:
                return (f"{self.joint} {in_unit_of(value, self.unit)} is outside its limits {limits_text(self)} "
                        "(pr2.urdf)")
            return (f"must be between {_num(self.minimum) or '-inf'} and {_num(self.maximum) or 'inf'}"
                    f"{unit}, got {_num(value)}")
        if self.kind == "bool":
            return f"must be true or false, got {as_written(value)}"
        if self.kind == "choice":
            close = difflib.get_close_matches(str(value), self.choices, n=1) if isinstance(value, str) else []
            hint = f"; did you mean '{close[0]}'?" if close else ""
            return f"must be one of {', '.join(self.choices)}, got {as_written(value)}{hint}"
        if self.kind == "str":
            return f"must be text, got {as_written(value)}"
        if self.kind == "frame":
            return f"must be a frame name, got {as_written(value)}"
        if self.kind == "joints":
            group = _joint_group(self.joints) or f"'{self.name}'"
            wanted = (f"{group}, which has {len(self.joints)} joints: {', '.join(self.joints)}; give one angle "
                      f"in {self.unit} for each, in this order")
            if isinstance(value, list):
                return f"{len(value)} angle{'s' * (len(value) != 1)} for {wanted}"
            return f"must be a list of angles for {wanted}; got {as_written(value)}"
        fields = f" of mappings with {', '.join(f.name for f in self.item)}" if isinstance(self.item, tuple) else ""
        return f"must be a list{fields}, got {as_written(value)}"

    def _item_problem(self, error: dict[str, Any]) -> str | None:
        """A problem of one item of a list of mappings, said with the item's number."""
        index, *rest = error["loc"]
        label = f"{self.each or 'item'} {index + 1}"
        fields = [f.name for f in self.item]
        if not rest and error["type"] in ("model_type", "model_attributes_type", "dict_type"):
            return f"{label} must be a mapping with {', '.join(fields)}, got {as_written(error['input'])}"
        if len(rest) == 1 and error["type"] == "extra_forbidden":
            hint = did_you_mean(rest[0], fields) or f"; the fields are {', '.join(fields)}"
            return f"{label}: unknown field '{rest[0]}'{hint}"
        if len(rest) == 1 and error["type"] == "missing":
            field = next(f for f in self.item if f.name == rest[0])
            return f"{label}: missing field '{field.name}' ({field.description})"
        if error["type"] == "value_error":
            return f"{label}: {error['ctx']['error']}"
        return None


def reworded(err: ValidationError, say: Callable[[dict[str, Any]], str | None]) -> ValidationError:
    """`err` with the problems `say(error)` words (a message, or None to keep pydantic's)."""
    errors: list[Any] = []
    for error in err.errors(include_url=False):
        message = say(error)
        errors.append(error if message is None else {
            "type": "value_error", "loc": error["loc"], "input": error["input"],
            "ctx": {"error": ValueError(message)}})
    return ValidationError.from_exception_data(err.title, errors)


def did_you_mean(word: Any, options: Any) -> str:
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def as_written(value: Any) -> str:
    """A value as a person wrote it in YAML, short."""
    if isinstance(value, bool):
        return str(value).lower()
    if value is None:
        return "null"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, (dict, list)):
        return "a mapping" if isinstance(value, dict) else "a list"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def yaml_text(value: Any) -> str:
    """A value as YAML writes it on one line: true, right, [bump], ''."""
    return yaml.safe_dump([value], default_flow_style=True, width=math.inf).strip()[1:-1]


def _in_unit(si: float, unit: str, inward: Callable[[float], int]) -> float | None:
    """A URDF limit in `unit` to URDF_DIGITS, rounded inward (ceil for a lower limit, floor for an
    upper one); 1e-6 of the last digit forgives the division (0.33 m / 0.01 is 33 cm, not 32.99)."""
    if math.isinf(si):
        return None
    scaled = si / UNITS[unit][1] * 10**URDF_DIGITS
    return inward(scaled + (1e-6 if inward is math.floor else -1e-6)) / 10**URDF_DIGITS


def in_unit_of(value: float, unit: str) -> str:
    """A value as people write it, with its unit: 90°, 33 cm."""
    return f"{_num(value)}°" if unit == "deg" else f"{_num(value)} {unit}".rstrip()


def limits_text(param: Param) -> str:
    """A joint's range in the unit people write: -133°..0°, 0..33 cm, or continuous (no limits)."""
    if param.minimum is None or param.maximum is None:
        return "continuous"
    if param.unit == "deg":
        return f"{in_unit_of(param.minimum, 'deg')}..{in_unit_of(param.maximum, 'deg')}"
    return f"{_num(param.minimum)}..{in_unit_of(param.maximum, param.unit)}"


def _joint_group(joints: tuple[str, ...]) -> str:
    """What a list of joints moves, in words ("the right arm"), or "" when it is not one arm."""
    return next((f"the {side} arm" for side, names in ARM_JOINTS.items() if list(joints) == names), "")


def _num(value: float | None) -> str:
    if value is None:
        return ""
    try:
        return f"{value:g}"
    except OverflowError:   # an int too large for a float
        return as_written(value)


def camel_case(name: str) -> str:
    """A model's name from a block's or parameter's: key_frames -> KeyFrames."""
    return "".join(part.capitalize() for part in name.split("_"))
