"""The models of behavior files, built from the blocks' declarations, and their JSON Schema.

A behavior file is a BehaviorFile: a Machine (start, outcomes, states) with a format, a name
and a description. A state is a union tagged by its `block` (or `library`, a LibraryState:
a saved entry of the states library run as the node): each block's state model holds its
`params` model, made of its Params' fields (executive.params), and a container's state holds
a child Machine, so the models are recursive. `rosco blocks --schema` prints
`behavior_schema()`, the JSON Schema of these models, so the schema and the validator are one.

executive.behavior validates a file through these models one state at a time (`ONE_LEVEL` in
the validation context leaves a machine's states as written): rosco.schema finds a problem's
line and field by walking the models' static types, which cannot follow a union to the arm
its tag chose, so each state is validated by its own block's model.
"""
from __future__ import annotations

from functools import cache
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (ConfigDict, Discriminator, Field, Tag, ValidationError, ValidationInfo, WrapValidator,
                      create_model, model_validator)

from executive.blocks import Block, registry
from executive.confine import ENTRY_NAME
from executive.params import as_written, camel_case, did_you_mean, reworded
from rosco.schema import StrictModel, json_schema

FORMAT = 1
ONE_LEVEL = "one_level"
DEFAULT_OUTCOMES = ("succeeded", "aborted")
SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def _state_as_written(value: Any, handler: Any, info: ValidationInfo) -> Any:
    """A state of a machine: its block's model, or (ONE_LEVEL) left for the caller to validate."""
    return value if (info.context or {}).get(ONE_LEVEL) else handler(value)


def _format_in_words(value: Any, handler: Any) -> Any:
    try:
        return handler(value)
    except ValidationError:
        raise ValueError(f"must be {FORMAT} (this executive reads format {FORMAT}), got {as_written(value)}") from None


class Machine(StrictModel):
    """A state machine: where it starts, how it can end, and its states by name."""

    start: str = Field(description="the name of the state the machine begins in")
    outcomes: list[Annotated[str, Field(min_length=1)]] = Field(
        default_factory=lambda: list(DEFAULT_OUTCOMES),
        description="the names the machine can end with, e.g. [succeeded, aborted] (preempted is always one)")
    states: Annotated[dict[str, State], Field(min_length=1)] = Field(  # noqa: F821 - the union, made by models()
        description="the states by name, each a block with its params and transitions")


class BehaviorFile(Machine):
    """A behavior file: a named state machine."""

    model_config = ConfigDict(title="ROSCo-LCM behavior", json_schema_extra={"$schema": SCHEMA_DIALECT})

    format: Annotated[Literal[FORMAT], WrapValidator(_format_in_words)] = Field(  # type: ignore[valid-type]
        description=f"the version of the file format: {FORMAT}, the one this executive reads")
    name: str = Field(min_length=1, description="the behavior's name")
    description: str = Field("", description="what the behavior does")


def _entry_name_in_words(value: Any, handler: Any) -> Any:
    try:
        return handler(value)
    except ValidationError:
        raise ValueError(f"must name a library entry (a letter, then letters, digits, _ and -), got "
                         f"{as_written(value)}; see `rosco library list`") from None


class LibraryState(StrictModel):
    """A state that runs a saved entry of the states library: its block, parameters and child
    machine as saved; the behavior gives only where its outcomes go."""

    library: Annotated[str, Field(pattern=ENTRY_NAME.pattern), WrapValidator(_entry_name_in_words)] = Field(
        description="the name of the library entry to run here, as `rosco library list` shows it")
    description: str = Field("", description="what this state is for")
    transitions: dict[str, str] = Field(default_factory=dict, description=(
        "where each outcome of the entry goes: a state of this machine or one of its outcomes "
        "(`rosco library show NAME` lists the entry's outcomes)"))


class BlockParams(StrictModel):
    """The base of a block's params model: problems said in the block's terms."""

    block: ClassVar[type[Block]]

    @model_validator(mode="wrap")
    @classmethod
    def _in_words(cls, data: Any, handler: Any) -> Any:
        try:
            return handler(data)
        except ValidationError as err:
            raise reworded(err, cls._problem) from None

    @classmethod
    def _problem(cls, error: dict[str, Any]) -> str | None:
        block, loc = cls.block, error["loc"]
        declared = [p.name for p in block.params]
        if not loc and error["type"] in ("model_type", "model_attributes_type", "dict_type"):
            return f"must be a mapping of parameter names to values, got {as_written(error['input'])}"
        if len(loc) == 1 and error["type"] == "extra_forbidden":
            hint = did_you_mean(loc[0], declared) or (
                f"; its parameters: {', '.join(declared)}" if declared else f"; {block.name} has no parameters")
            return f"{block.name} has no parameter '{loc[0]}'{hint}"
        if len(loc) == 1 and error["type"] == "missing":
            return f"{block.name} needs '{loc[0]}' ({block.param(str(loc[0])).description})"
        return None


@cache
def params_model(block: type[Block]) -> type[BlockParams]:
    """The model of a block's `params`: one field per declared Param."""
    name = f"{camel_case(block.name)}Params"
    model = create_model(name, __base__=BlockParams, __doc__=f"The parameters of {block.name}.",
                         **{p.name: p.field(camel_case(block.name)) for p in block.params})
    model.block = block
    return model


@cache
def state_model(block: type[Block]) -> type[StrictModel]:
    """The model of a state running `block`: the union's arm for `block: <name>` (a container's
    holds the Machine, which models() completes: call it first)."""
    fields: dict[str, Any] = {
        "block": (Literal[block.name], Field(description=block.doc)),
        "description": (str, Field("", description="what this state is for")),
        "params": (params_model(block), Field(default_factory=dict, validate_default=True,
                                              description=f"the parameters of {block.name}")),
        "transitions": (dict[str, str], Field(
            default_factory=dict, description=f"where each outcome of the state goes: a state of this machine or one "
                                              f"of its outcomes ({block.name} ends {', '.join(block.all_outcomes())}"
                                              f"{' or as its child machine' if block.container else ''})")),
    }
    if block.container:
        fields["machine"] = (Machine, Field(description="the child machine: its start, outcomes and states"))
    return create_model(f"{camel_case(block.name)}State", __base__=StrictModel, __doc__=block.doc, **fields)


def product_blocks() -> dict[str, type[Block]]:
    """The blocks behavior files may use (tests register their own, named test_*)."""
    return {name: block for name, block in sorted(registry().items()) if not name.startswith("test_")}


def _state_tag(value: Any) -> str | None:
    """Which arm of the state union `value` is: its block's name, or "library" for a library node."""
    if isinstance(value, dict):
        return value.get("block") if "block" in value or "library" not in value else "library"
    return getattr(value, "block", "library")


@cache
def models() -> type[BehaviorFile]:
    """The file model, completed with the union of every product block's state and the library
    node (built once)."""
    arms = (*(Annotated[state_model(block), Tag(name)] for name, block in product_blocks().items()),
            Annotated[LibraryState, Tag("library")])
    state = Annotated[Union[arms], Discriminator(_state_tag), WrapValidator(_state_as_written)]  # noqa: UP007
    namespace = {"State": state}
    Machine.model_rebuild(_types_namespace=namespace)
    BehaviorFile.model_rebuild(_types_namespace=namespace)
    for block in product_blocks().values():
        state_model(block).model_rebuild()
    return BehaviorFile


def behavior_schema() -> dict[str, Any]:
    """The JSON Schema of behavior files (`rosco blocks --schema`): the models' own."""
    return json_schema(models())


__all__ = ["DEFAULT_OUTCOMES", "FORMAT", "ONE_LEVEL", "BehaviorFile", "BlockParams", "LibraryState", "Machine",
           "behavior_schema", "models", "params_model", "product_blocks", "state_model"]
