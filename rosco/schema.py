"""Validating YAML data against pydantic models, with every problem a line a person can act on.

The one schema layer of the product's files (launch sets, behaviors, homes, deployments,
library entries): a file is read with `rosco.yamlfile.load` (LineDict / LineList data that
knows its lines), then

    model = schema.validate(MyFile, data, path, place=describe)

returns the model or raises SchemaError listing ALL the file's problems, in file order, one
line each: `FILE:LINE: PLACE: field 'FIELD': what is wrong; what to do`.

- LINE is the line of the key or list item the error is about, found along pydantic's `loc`.
- PLACE comes from `place(loc)`, asked about the path's prefixes, deepest first, and
  answering None for a prefix that is no place: e.g. ('states', 'open_drawer', 'machine',
  'states', 'grasp') -> "state 'open_drawer/grasp'". FIELD is the rest of the path
  (`params.seconds`, `args[2]`); without `place`, the whole path (`processes[1].name`). A list's
  items are numbered from 1, as people count them and as every message says ("key frame 1",
  "item 1"): `processes[1]` is the first process.

Models derive from StrictModel: unknown keys are errors with a did-you-mean; no type coercion
(a quoted "yes" is not true, "10" is not 10; an int is a float); no .nan / .inf in any float
field (FiniteFloat says the same outside StrictModel). In strict mode tuples, Paths and Enums
want instances: declare lists and Literal, or give such a field `Field(strict=False)`.

Writing the "what to do": a built-in type or constraint error reads "must be a number >= 0,
got -1", followed by "; set it to <description>" when the field has a `description` (write it
so it reads after "set it to" / "give", e.g. "the seconds to wait before a restart"). A
validator raises ValueError with its own complete message, or FieldError to put the message
on one of the model's fields (or deeper) from a model validator. Validators get
`info.context`: the caller's `context` plus "source", the file's Path. After validation,
`line_of(model)` is the line its mapping started at, for checks across models.
"""
from __future__ import annotations

import difflib
import math
import re
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import AllowInfNan, BaseModel, ConfigDict, PrivateAttr, ValidationError, model_validator
from pydantic.fields import FieldInfo

from rosco.errors import UserError
from rosco.yamlfile import LineDict

Loc = tuple[str | int, ...]
Place = Callable[[Loc], str | None]
M = TypeVar("M", bound=BaseModel)

FiniteFloat = Annotated[float, AllowInfNan(False)]

# What a value must be, by pydantic error type, in the words of the YAML the user wrote.
_EXPECTED = {
    "bool_type": "true or false", "bool_parsing": "true or false",
    "int_type": "a whole number", "int_parsing": "a whole number", "int_from_float": "a whole number",
    "float_type": "a number", "float_parsing": "a number",
    "finite_number": "a finite number (not .nan or .inf)",
    "string_type": "text", "list_type": "a list", "tuple_type": "a list", "set_type": "a list",
    "dict_type": "a mapping", "model_type": "a mapping", "model_attributes_type": "a mapping",
    "none_required": "null",
}
_BOUNDS = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="),
           "less_than": ("lt", "<"), "less_than_equal": ("le", "<=")}


class SchemaError(UserError):
    """All the problems of one file, one self-contained line each, in file order."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        super().__init__("\n".join(problems))


class FieldError(ValueError):
    """A validator's problem with one of the model's fields: `FieldError("not both", "cmd")`.

    `loc` continues the location of the model being validated, so a model validator can put
    the message on the line of the field (or of an item: `FieldError(msg, "processes", 2)`).
    """

    def __init__(self, message: str, *loc: str | int) -> None:
        super().__init__(message)
        self.loc: Loc = loc


class StrictModel(BaseModel):
    """The base of every file model: no unknown keys, no coercion, no .nan / .inf."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)
    _line: int = PrivateAttr(default=0)

    @model_validator(mode="wrap")
    @classmethod
    def _remember_line(cls, data: Any, handler: Callable[[Any], Any]) -> Any:
        model = handler(data)
        if isinstance(data, LineDict):
            model._line = data.line
        return model


def require_unique_names(items: list[Any], field: str, message: Callable[[str], str]) -> None:
    """FieldError on the `name` of the first item of `items` (the model's list `field`) whose
    name an earlier item already has: for a model validator over a list of named things."""
    seen: set[str] = set()
    for index, item in enumerate(items):
        if item.name in seen:
            raise FieldError(message(item.name), field, index, "name")
        seen.add(item.name)


def line_of(model: BaseModel) -> int:
    """The line of the mapping a StrictModel was validated from (0 if not from a LineDict)."""
    return getattr(model, "_line", 0) or 0


def json_schema(model_cls: type[BaseModel]) -> dict[str, Any]:
    """The JSON Schema of the files `model_cls` validates (for editors and documentation)."""
    return model_cls.model_json_schema(mode="validation")


def validate(model_cls: type[M], data: Any, source: Path | str, *,
             context: dict[str, Any] | None = None, place: Place | None = None) -> M:
    """`model_cls.model_validate(data)`, or SchemaError with every problem, one line each."""
    try:
        return model_cls.model_validate(data, context={**(context or {}), "source": Path(source)})
    except ValidationError as err:
        raise SchemaError(_problems(err, model_cls, data, source, place)) from None


# --- turning pydantic's errors into lines ------------------------------------------------------

class _Problem(typing.NamedTuple):
    line: int
    head: str             # "FILE:LINE: PLACE: field 'FIELD':"
    expected: str | None  # "a number" for type errors, merged across a union's arms
    got: str
    text: str

    def line_text(self) -> str:
        return f"{self.head} {self.text}"


def _problems(err: ValidationError, model_cls: type[BaseModel], data: Any, source: Path | str,
              place: Place | None) -> list[str]:
    found: list[_Problem] = []
    for error in err.errors(include_url=False):
        problem = _problem(error, model_cls, data, source, place)
        previous = found[-1] if found else None
        if (previous and previous.head == problem.head and previous.expected and problem.expected
                and previous.got == problem.got):  # a union: "must be text or a list, got 5"
            either = f"{previous.expected} or {problem.expected}"
            found[-1] = previous._replace(expected=either, text=f"must be {either}, got {problem.got}")
        elif problem not in found:
            found.append(problem)
    return [problem.line_text() for problem in sorted(found, key=lambda p: p.line)]


def _problem(error: Any, model_cls: type[BaseModel], data: Any, source: Path | str,
             place: Place | None) -> _Problem:
    loc: Loc = tuple(error["loc"])
    raised = (error.get("ctx") or {}).get("error")
    if isinstance(raised, FieldError):
        loc += raised.loc
    spot = _Spot(model_cls, data, loc, unknown_key=error["type"] == "extra_forbidden")
    where, start = _place(spot, place)
    field = spot.path(start)
    head = f"{source}:{spot.line}:" + (f" {where}:" if where else "") + (f" field '{field}':" if field else "")
    expected, got, text = _message(error, raised, spot)
    return _Problem(spot.line, head, expected, got, text)


def _place(spot: _Spot, place: Place | None) -> tuple[str | None, int]:
    """The deepest place `place` names along the loc (no deeper than the field's model), and
    where the field's path starts after it."""
    for end in range(spot.field_at, -1, -1) if place else ():
        where = place(tuple(spot.kept[:end]))
        if where is not None:
            return where, end
    return None, 0


class _Spot:
    """Where an error's loc points: the data's line, and the model field that holds the value.

    Walks the data (for lines) and the models (for field names) together; loc parts that are
    neither a key of the data nor a field (pydantic's union tags like 'list[str]', '[key]')
    are skipped.
    """

    def __init__(self, model_cls: type[BaseModel], data: Any, loc: Loc, unknown_key: bool) -> None:
        node, model = data, model_cls
        self.line = getattr(data, "line", 0) or 1
        self.kept: list[str | int] = []
        self.steps: list[str] = []                  # kept, as written in a path: 'args', '[2]'
        self.field_at: int = 0
        self.owner: type[BaseModel] | None = None   # the model owning the field
        self.info: FieldInfo | None = None
        last_is_field = False
        for part in loc:
            fields = _fields(model)
            is_field = isinstance(part, str) and part in fields
            present = _has(node, part)
            if not (is_field or present):
                continue
            last_is_field = is_field
            if is_field:
                self.field_at, self.owner, self.info = len(self.kept), model, fields[part]
                model = _inner_model(fields[part].annotation)
            self.kept.append(part)
            self.steps.append(f"[{part + 1}]" if isinstance(node, list) else str(part))  # counted from 1
            if present:
                self.line = _line(node, part, self.line)
                node = node[part]
            else:
                node = None
        if unknown_key and self.kept:
            self.field_at, self.owner, self.info = len(self.kept) - 1, model, None
        elif model is not None and not last_is_field:  # the error is about a model's mapping
            self.field_at, self.owner, self.info = len(self.kept), model, None
        self.tail_is_field = self.field_at == len(self.kept) - 1

    def path(self, start: int) -> str:
        text = ""
        for step in self.steps[start:]:
            text += step if step.startswith("[") or not text else f".{step}"
        return text


def _fields(model: type[BaseModel] | None) -> dict[str, FieldInfo]:
    if model is None:
        return {}
    return {info.alias or name: info for name, info in model.model_fields.items()}


def _inner_model(annotation: Any) -> type[BaseModel] | None:
    """The model a field holds, directly or in a list, a mapping's values or an Optional."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        inner = _inner_model(arg)
        if inner is not None:
            return inner
    return None


def _has(node: Any, part: str | int) -> bool:
    if isinstance(node, dict):
        return part in node
    return isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)


def _line(node: Any, part: str | int, default: int) -> int:
    if isinstance(node, dict):
        return getattr(node, "key_lines", {}).get(part, default)
    lines = getattr(node, "item_lines", None)
    return lines[part] if lines else default


def _message(error: Any, raised: Exception | None, spot: _Spot) -> tuple[str | None, str, str]:
    """(what the value must be, what it is, the message with its advice)."""
    kind, ctx = error["type"], error.get("ctx") or {}
    got = _got(error.get("input"))
    description = spot.info.description if spot.info is not None and spot.tail_is_field else None
    if kind == "missing":
        return None, got, "is missing; " + (f"give {description}" if description else "add it")
    if kind == "extra_forbidden":
        allowed = list(_fields(spot.owner))
        close = difflib.get_close_matches(str(spot.kept[-1]), allowed, n=1, cutoff=0.6)
        advice = f"did you mean '{close[0]}'?" if close else f"allowed fields: {', '.join(allowed)}"
        return None, got, f"unknown field; {advice}"
    if raised is not None and str(raised):
        return None, got, str(raised)
    expected = _EXPECTED.get(kind)
    if kind in _BOUNDS:
        key, sign = _BOUNDS[kind]
        bound = ctx[key]
        expected = f"a number {sign} {bound:g}" if isinstance(bound, (int, float)) else f"{sign} {bound}"
    if kind in ("literal_error", "enum"):
        expected = f"one of {ctx['expected']}"
    if kind == "string_pattern_mismatch":
        expected = f"text matching {ctx['pattern']}"
    if kind in ("too_short", "too_long"):
        bound, count = (ctx["min_length"], "at least") if kind == "too_short" else (ctx["max_length"], "at most")
        text = f"must have {count} {bound} item{'s' if bound != 1 else ''}, got {ctx['actual_length']}"
    elif expected:
        text = f"must be {expected}, got {got}"
    else:
        text = f"{error['msg'][:1].lower()}{error['msg'][1:]}, got {got}"
    if kind in ("literal_error", "enum") and isinstance(error.get("input"), str):
        close = difflib.get_close_matches(error["input"], re.findall(r"'([^']*)'", ctx["expected"]), n=1)
        text += f"; did you mean '{close[0]}'?" if close else ""
    elif description:
        text += f"; set it to {description}"
    return expected, got, text


def _got(value: Any) -> str:
    """A value as the user wrote it in YAML, short."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


__all__ = ["FieldError", "FiniteFloat", "Loc", "Place", "SchemaError", "StrictModel", "json_schema",
           "line_of", "require_unique_names", "validate"]
