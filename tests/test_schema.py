"""Pydantic models over YAML data: every problem of a file on its own line, at the line of the
key or item it is about, with the place and the field named."""
from __future__ import annotations

from typing import Literal

import pytest
from pydantic import Field, TypeAdapter, ValidationError, ValidationInfo, field_validator, model_validator

from rosco.errors import UserError
from rosco.schema import FieldError, FiniteFloat, Loc, SchemaError, StrictModel, json_schema, line_of, validate
from rosco.yamlfile import loads


class Params(StrictModel):
    seconds: FiniteFloat = Field(1.0, ge=0, description="the seconds to wait")
    speed: float = 0.1
    mode: Literal["fast", "slow"] = "fast"


class State(StrictModel):
    block: str
    params: Params = Params()
    machine: Machine | None = None

    @model_validator(mode="after")
    def _known_block(self) -> State:
        if self.block == "slep":
            raise FieldError("unknown block 'slep'; did you mean 'sleep'?", "block")
        return self


class Machine(StrictModel):
    start: str
    states: dict[str, State]
    tags: list[str] = Field(default_factory=list)


State.model_rebuild()


def problems(text: str, model: type[StrictModel] = Machine, **kwargs: object) -> list[str]:
    with pytest.raises(SchemaError) as err:
        validate(model, loads(text, "b.yaml"), "b.yaml", **kwargs)
    assert str(err.value) == "\n".join(err.value.problems)
    return err.value.problems


def state_place(loc: Loc) -> str | None:
    """('states', 'a', 'machine', 'states', 'b') -> "state 'a/b'", like the executive's paths."""
    if len(loc) < 2 or len(loc) % 3 != 2 or loc[0] != "states":
        return None
    if any(loc[i:i + 2] != ("machine", "states") for i in range(2, len(loc) - 2, 3)):
        return None
    return "state '" + "/".join(str(loc[i]) for i in range(1, len(loc), 3)) + "'"


NESTED = """\
start: open
states:
  open:
    block: sleep
    machine:
      start: grasp
      states:
        grasp:
          block: sleep
          params:
            seconds: -3
"""


def test_a_wrong_field_three_levels_down_gets_its_line() -> None:
    assert problems(NESTED) == [("b.yaml:11: field 'states.open.machine.states.grasp.params.seconds': "
                                 "must be a number >= 0, got -3; set it to the seconds to wait")]


def test_the_place_callable_names_the_state() -> None:
    assert problems(NESTED, place=state_place) == [
        ("b.yaml:11: state 'open/grasp': field 'params.seconds': must be a number >= 0, got -3; "
         "set it to the seconds to wait")]


@pytest.mark.parametrize("written", [".nan", ".NaN", ".inf", "-.inf", "+.Inf"])
def test_nan_and_inf_are_refused_in_every_float_field(written: str) -> None:
    shown = {".nan": ".nan", ".NaN": ".nan", ".inf": ".inf", "-.inf": "-.inf", "+.Inf": ".inf"}[written]
    text = f"start: a\nstates:\n  a:\n    block: sleep\n    params: {{seconds: {written}, speed: {written}}}\n"
    assert problems(text) == [
        (f"b.yaml:5: field 'states.a.params.seconds': must be a finite number (not .nan or .inf), "
         f"got {shown}; set it to the seconds to wait"),
        f"b.yaml:5: field 'states.a.params.speed': must be a finite number (not .nan or .inf), got {shown}"]


def test_finite_float_outside_a_strict_model() -> None:
    adapter = TypeAdapter(FiniteFloat)
    assert adapter.validate_python(2) == 2.0
    with pytest.raises(ValidationError, match="finite_number"):
        adapter.validate_python(float("inf"))


def test_an_unknown_key_gets_a_suggestion() -> None:
    text = "start: a\nstates:\n  a:\n    block: sleep\n    parms: {}\n    zzz: 1\n"
    assert problems(text, place=state_place) == [
        "b.yaml:5: state 'a': field 'parms': unknown field; did you mean 'params'?",
        "b.yaml:6: state 'a': field 'zzz': unknown field; allowed fields: block, params, machine"]


def test_every_problem_is_reported_in_file_order() -> None:
    """A model's own validator (state 'd') runs once its fields are valid."""
    text = """\
tags: [a, 5]
states:
  a:
    block: sleep
    params: {seconds: "2", mode: slwo}
  b: 7
  c:
    params: {speed: true}
  d:
    block: slep
"""
    assert problems(text, place=state_place) == [
        "b.yaml:1: field 'start': is missing; add it",
        "b.yaml:1: field 'tags[2]': must be text, got 5",
        "b.yaml:5: state 'a': field 'params.seconds': must be a number, got '2'; set it to the seconds to wait",
        ("b.yaml:5: state 'a': field 'params.mode': must be one of 'fast' or 'slow', got 'slwo'; "
         "did you mean 'slow'?"),
        "b.yaml:6: state 'b': must be a mapping, got 7",
        "b.yaml:7: state 'c': field 'block': is missing; add it",
        "b.yaml:8: state 'c': field 'params.speed': must be a number, got true",
        "b.yaml:10: state 'd': field 'block': unknown block 'slep'; did you mean 'sleep'?"]


def test_items_are_counted_from_one_as_people_count() -> None:
    """Every file numbers list items from 1 (as "key frame 1", "item 1"): no option counts from 0."""
    text = "start: a\ntags: [5, a]\nstates: {a: {block: sleep}}\n"
    assert problems(text) == ["b.yaml:2: field 'tags[1]': must be text, got 5"]
    with pytest.raises(TypeError):
        validate(Machine, loads(text, "b.yaml"), "b.yaml", first_index=0)  # type: ignore[call-arg]


def test_the_error_is_a_user_error_for_the_cli() -> None:
    with pytest.raises(UserError):
        validate(Machine, loads("start: 1\n", "b.yaml"), "b.yaml")


class Command(StrictModel):
    cmd: str | list[str]
    count: int = 1
    flag: bool = False
    where: str = ""

    @field_validator("where")
    @classmethod
    def _known(cls, value: str, info: ValidationInfo) -> str:
        if value not in info.context["known"]:
            raise ValueError(f"'{value}' is not one of {sorted(info.context['known'])} "
                             f"(from {info.context['source'].name}); pick one")
        return value


def test_no_coercion_and_union_types_read_as_one_problem() -> None:
    text = "cmd: 5\ncount: '10'\nflag: 'yes'\nwhere: attic\n"
    assert problems(text, Command, context={"known": {"kitchen"}}) == [
        "b.yaml:1: field 'cmd': must be text or a list, got 5",
        "b.yaml:2: field 'count': must be a whole number, got '10'",
        "b.yaml:3: field 'flag': must be true or false, got 'yes'",
        "b.yaml:4: field 'where': 'attic' is not one of ['kitchen'] (from b.yaml); pick one"]


def test_a_valid_file_gives_the_model_and_its_lines() -> None:
    machine = validate(Machine, loads(NESTED.replace("-3", "3"), "b.yaml"), "b.yaml")
    grasp = machine.states["open"].machine.states["grasp"]  # type: ignore[union-attr]
    assert grasp.params.seconds == 3.0 and isinstance(grasp.params.seconds, float)
    assert (line_of(machine), line_of(machine.states["open"]), line_of(grasp)) == (1, 4, 9)


def test_json_schema_documents_the_format() -> None:
    schema = json_schema(Machine)
    params, machine = schema["$defs"]["Params"], schema["$defs"]["Machine"]
    assert params["additionalProperties"] is False
    assert params["properties"]["seconds"]["description"] == "the seconds to wait"
    assert params["properties"]["mode"]["enum"] == ["fast", "slow"]
    assert schema["$ref"] == "#/$defs/Machine" and machine["required"] == ["start", "states"]
