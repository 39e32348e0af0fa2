"""The world's files, read and checked before anything is built.

A home is `home.yaml` (format, name, floor, rooms, walls, mechanisms) and the files it
`include`s (more mechanisms), all in the home's folder. Every file is read with
rosco.yamlfile (duplicate keys, bad bytes and hostile documents refused) and checked with
pydantic models through rosco.schema, in two passes whose problems are reported together:

1. each file against its model: the home's fields, and every mechanism entry's name, kind
   (one of the registered kinds), pose and attached entries;
2. each entry's `params` against its kind's `Params` model, declared next to the kind's
   class, with the rooms and the mechanisms declared before it at hand (a switch controls a
   room, a button unlocks a door).

Then names are checked unique across the files. HomeFileError lists every problem found,
one line each: `FILE:LINE: mechanism 'living_light': field 'params.style': ...; ...`.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Protocol

from pydantic import AfterValidator, ConfigDict, Field, ValidationInfo, create_model, field_validator, model_validator

from rosco import schema
from rosco.schema import FieldError, FiniteFloat, Loc, SchemaError, StrictModel
from rosco.yamlfile import LineDict, LineList, YamlFileError, load


class MechanismKind(Protocol):
    """What the files need of a mechanism class (world.core.Mechanism): its kind's name and its
    parameters' model. A protocol, so that core (which builds from the files) is the only one
    of the two that imports the other."""

    kind: ClassVar[str]
    Params: ClassVar[type[StrictModel]]


HOME_FORMAT = 1
RESERVED_NAMES = ("lights",)   # ground truth lists the rooms' lights under this key

Positive = Annotated[FiniteFloat, Field(gt=0)]
Fraction = Annotated[FiniteFloat, Field(ge=0, le=1)]
XY = Annotated[list[FiniteFloat], Field(min_length=2, max_length=2)]
XYZ = Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]
RGBA = Annotated[list[Fraction], Field(min_length=4, max_length=4)]
Size2 = Annotated[list[Positive], Field(min_length=2, max_length=2)]
Size3 = Annotated[list[Positive], Field(min_length=3, max_length=3)]


class HomeFileError(SchemaError):
    """A home whose files cannot be built: every problem, one line each naming file:line."""


# -- the home file ------------------------------------------------------------------------------

class PoseSpec(StrictModel):
    """Where an entry is: in the world frame, or in its parent's frame for an attached entry."""

    xyz: XYZ = Field([0.0, 0.0, 0.0], description="the position [x, y, z] in m")
    rpy_deg: XYZ = Field([0.0, 0.0, 0.0], description="roll, pitch, yaw [r, p, y] in degrees")


class FloorSpec(StrictModel):
    size: Size2 = Field(description="the floor's extent [x, y] in m")
    center: XY | None = Field(None, description="the floor's centre [x, y] in m (default: half its size)")
    rgba: RGBA = Field([0.75, 0.7, 0.62, 1.0], description="its colour [r, g, b, a], each 0..1")


class RoomSpec(StrictModel):
    name: str = Field(min_length=1, description="the room's name")
    bounds: Annotated[list[FiniteFloat], Field(min_length=4, max_length=4)] = Field(
        description="the room's rectangle [x_min, y_min, x_max, y_max] in m")
    light_on: bool = Field(True, description="whether its light is on at the start (true or false)")

    @model_validator(mode="after")
    def _ordered(self) -> "RoomSpec":
        x0, y0, x1, y1 = self.bounds
        if not (x0 < x1 and y0 < y1):
            raise FieldError(f"{self.bounds} is an empty rectangle; give [x_min, y_min, x_max, y_max] "
                             f"with x_min < x_max and y_min < y_max", "bounds")
        return self


class WallSpec(StrictModel):
    from_: XY = Field(alias="from", description="one end [x, y] of the wall's centre line in m")
    to: XY = Field(description="the other end [x, y] in m")
    height: Positive = Field(2.4, description="the wall's height in m")
    thickness: Positive = Field(0.1, description="the wall's thickness in m")
    rgba: RGBA = Field([0.93, 0.92, 0.88, 1.0], description="its colour [r, g, b, a], each 0..1")


def include_problem(home_file: Path, text: str) -> str | None:
    """Why an include path cannot be used (it must name a file in the home's folder), or None."""
    folder = home_file.resolve().parent
    path = (folder / text).resolve()
    if not path.is_relative_to(folder):
        return (f"'{text}' is outside the home's folder {folder}; put the file in that folder "
                f"and give its path relative to it")
    if path == home_file.resolve():
        return "the home file includes itself; include only files of mechanisms"
    if not path.is_file():
        return f"there is no file {path}; give the path of a file in {folder}, relative to it"
    return None


def _include(text: str, info: ValidationInfo) -> str:
    problem = include_problem(info.context["source"], text)
    if problem:
        raise ValueError(problem)
    return text


class Entry(StrictModel):
    """One thing in the home: a mechanism, furniture, an object, a person, a tag."""

    name: str | None = Field(None, description="the mechanism's name, unique in the home")
    kind: str = Field(description="the mechanism's kind")
    pose: PoseSpec = PoseSpec()
    params: dict[Any, Any] = Field({}, description="the kind's parameters, a mapping")
    attached: list[Entry] = Field([], description="entries placed relative to this one, a list")

    @field_validator("name")
    @classmethod
    def _name(cls, name: str | None) -> str | None:
        if name is not None and not name.strip():
            raise ValueError("the name is empty; give the mechanism a name")
        if name in RESERVED_NAMES:
            raise ValueError(f"'{name}' is reserved (the ground truth lists the rooms' lights under "
                             f"it); choose another name")
        return name

    @field_validator("kind")
    @classmethod
    def _kind(cls, kind: str, info: ValidationInfo) -> str:
        kinds = sorted(info.context["kinds"])
        if kind not in kinds:
            close = difflib.get_close_matches(kind, kinds, n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            raise ValueError(f"unknown kind '{kind}'; {hint}known kinds: {', '.join(kinds)}")
        return kind


class TopEntry(Entry):
    """An entry of a file's `mechanisms` list: it has a name (attached ones may be named for it)."""

    name: str = Field(description="the mechanism's name, unique in the home")


class HomeFile(StrictModel):
    """home.yaml: the floor, rooms and walls, and the mechanisms here and in included files."""

    format: Literal[1] = Field(description=f"the file format: {HOME_FORMAT}")
    name: str | None = Field(None, description="the home's name (default: its folder's name)")
    floor: FloorSpec = FloorSpec(size=[20.0, 20.0])
    rooms: list[RoomSpec] = Field([], description="the rooms, a list")
    walls: list[WallSpec] = Field([], description="the walls, a list")
    include: list[Annotated[str, AfterValidator(_include)]] = Field(
        [], description="files of more mechanisms, by path relative to the home's folder")
    mechanisms: list[TopEntry] = Field([], description="the mechanisms, a list")

    @model_validator(mode="after")
    def _unique_rooms(self) -> "HomeFile":
        schema.require_unique_names(self.rooms, "rooms", lambda name: (
            f"a second room named '{name}'; give each room its own name"))
        return self


class IncludedFile(StrictModel):
    """A file a home includes: more mechanisms."""

    mechanisms: list[TopEntry] = Field(description="the mechanisms, a list")


# -- reading a home ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Declaration:
    """A checked entry, in build order (an entry before those attached to it)."""

    name: str
    kind: type[MechanismKind]
    pose: PoseSpec
    params: StrictModel
    parent: str | None          # the entry it is attached to: its pose is in that one's frame


@dataclass(frozen=True)
class World:
    """A home's checked files: the home file's model, and every entry to build."""

    home: HomeFile
    declarations: list[Declaration]


class _ParamsOf(StrictModel):
    """An entry's params against its kind's model (the entry's other fields are pass 1's)."""

    model_config = ConfigDict(extra="ignore")


@cache
def params_model(kind: type[MechanismKind]) -> type[_ParamsOf]:
    """The model of an entry's `params` of this kind; required if the kind has required params."""
    required = [name for name, info in kind.Params.model_fields.items() if info.is_required()]
    if required:
        spec: Any = Field(description=f"the {kind.kind}'s parameters, at least {', '.join(required)}")
    else:
        spec = Field(default_factory=kind.Params, description=f"the {kind.kind}'s parameters, a mapping")
    return create_model(f"{kind.__name__}Entry", __base__=_ParamsOf, params=(kind.Params, spec))


@dataclass(frozen=True)
class _Raw:
    """An entry as written, found walking a file's data (which may not have validated)."""

    loc: Loc
    data: Any
    name: str | None            # None: an entry without a usable name
    parent: str | None

    @property
    def place(self) -> str:
        if self.name:
            return f"mechanism '{self.name}'"
        if self.parent:
            return f"mechanism '{self.parent}': attached[{self.loc[-1] + 1}]"
        return f"mechanisms[{self.loc[-1] + 1}]"   # counted from 1, as in a field's path

    @property
    def line(self) -> int:
        lines = getattr(self.data, "key_lines", {})
        return lines.get("name") or getattr(self.data, "line", 0)


def _walk(items: Any, loc: Loc = ("mechanisms",), parent: str | None = None) -> Iterator[_Raw]:
    """Every entry of a `mechanisms` (or `attached`) list, in build order, with its name."""
    if not isinstance(items, list):
        return
    for index, item in enumerate(items):
        entry = item if isinstance(item, dict) else {}
        name = entry.get("name")
        if not isinstance(name, str) or not name.strip():
            name = f"{parent}_{entry.get('kind')}_{index}" if parent and name is None else None
        raw = _Raw((*loc, index), item, name, parent)
        yield raw
        if name:
            yield from _walk(entry.get("attached"), (*raw.loc, "attached"), name)


def _room_names(data: LineDict) -> dict[int, str]:
    """The rooms' names as written, by index."""
    rooms = data.get("rooms")
    return {index: room["name"] for index, room in enumerate(rooms if isinstance(rooms, list) else [])
            if isinstance(room, dict) and isinstance(room.get("name"), str)}


class _Reader:
    """Reads a home's files, collecting every problem (per file, by line) before giving up."""

    def __init__(self, home_file: Path, kinds: dict[str, type[MechanismKind]]) -> None:
        self.home_file, self.kinds = home_file, kinds
        self.problems: dict[Path, list[str]] = {}
        self.seen: dict[str, tuple[Path, int]] = {}             # name -> where it was first used
        self.declared: dict[str, type[MechanismKind]] = {}          # name -> kind, in build order
        self.params: dict[tuple[Path, Loc], StrictModel] = {}

    def read(self) -> World:
        data = self._load(self.home_file, "a home: format, name, floor, rooms, walls, include, mechanisms")
        home = self._validate(HomeFile, data, self.home_file)
        files = [(self.home_file, data, home)]
        includes = data.get("include")
        for text in includes if isinstance(includes, list) else []:
            if isinstance(text, str) and include_problem(self.home_file, text) is None:
                path = self.home_file.parent / text
                try:
                    included = self._load(path, "a list 'mechanisms:' of entries")
                except HomeFileError as err:
                    self._add(path, err.problems)
                    continue
                files.append((path, included, self._validate(IncludedFile, included, path)))
        rooms = list(_room_names(data).values())
        for path, file_data, _ in files:
            for raw in _walk(file_data.get("mechanisms")):
                self._check_entry(path, raw, rooms)
        if self.problems:
            raise HomeFileError([line for found in self.problems.values()
                                 for line in sorted(found, key=_line)])
        declarations = [d for path, _, model in files for d in self._declarations(path, model.mechanisms)]
        return World(home, declarations)

    def _load(self, path: Path, expect: str) -> LineDict:
        try:
            data = load(path, expect=expect)
        except YamlFileError as err:
            raise HomeFileError(err.problems) from None
        lines: list[tuple[int, bool]] = []
        data = _without_boolean_keys(data, lines)
        self._add(path, [f"{path}:{line}: YAML reads this key as {str(key).lower()} (unquoted on, off, yes, "
                         f"no, y and n are true or false); put the key in quotes, e.g. \"on\": false"
                         for line, key in lines])
        return data

    def _validate(self, model: type[StrictModel], data: LineDict, path: Path) -> Any:
        places = {raw.loc: raw.place for raw in _walk(data.get("mechanisms"))}
        places.update({("rooms", index): f"room '{name}'" for index, name in _room_names(data).items()})
        try:
            return schema.validate(model, data, path, context={"kinds": self.kinds}, place=places.get)
        except SchemaError as err:
            self._add(path, err.problems)
            return None

    def _check_entry(self, path: Path, raw: _Raw, rooms: list[str]) -> None:
        """Pass 2 for one entry: its name not used before, its params against its kind's."""
        if not raw.name:
            return                          # pass 1 said so
        if raw.name in self.seen:
            first, first_line = self.seen[raw.name]
            named = isinstance(raw.data, dict) and "name" in raw.data
            self._add(path, [f"{path}:{raw.line}: {raw.place}:" + (" field 'name':" if named else "")
                             + f" the name is already used by the mechanism at {first}:{first_line}; "
                             + ("give each mechanism its own name" if named else "give this one a 'name'")])
            return
        self.seen[raw.name] = (path, raw.line)
        kind = self.kinds.get(raw.data.get("kind")) if isinstance(raw.data, dict) else None
        if kind is None:
            return
        context = {"rooms": rooms, "declared": dict(self.declared)}
        self.declared[raw.name] = kind
        if not isinstance(raw.data.get("params", {}), dict):
            return
        try:
            entry = schema.validate(params_model(kind), raw.data, path, context=context,
                                    place=lambda loc: raw.place if loc == () else None)
        except SchemaError as err:
            self._add(path, err.problems)
            return
        self.params[path, raw.loc] = entry.params

    def _declarations(self, path: Path, entries: list[Entry], loc: Loc = ("mechanisms",),
                      parent: str | None = None) -> Iterator[Declaration]:
        for index, entry in enumerate(entries):
            name = entry.name or f"{parent}_{entry.kind}_{index}"
            yield Declaration(name, self.kinds[entry.kind], entry.pose,
                              self.params[path, (*loc, index)], parent)
            yield from self._declarations(path, entry.attached, (*loc, index, "attached"), name)

    def _add(self, path: Path, problems: list[str]) -> None:
        if problems:
            self.problems.setdefault(path, []).extend(problems)


def _without_boolean_keys(node: Any, found: list[tuple[int, bool]]) -> Any:
    """The data without keys YAML read as true / false (`on: false`), each noted with its line."""
    if isinstance(node, LineDict):
        copy = LineDict()
        copy.line, copy.key_lines = node.line, {}
        for key, value in node.items():
            if isinstance(key, bool):
                found.append((node.key_lines[key], key))
                continue
            copy[key] = _without_boolean_keys(value, found)
            copy.key_lines[key] = node.key_lines[key]
        return copy
    if isinstance(node, LineList):
        copy_list = LineList(_without_boolean_keys(item, found) for item in node)
        copy_list.line, copy_list.item_lines = node.line, node.item_lines
        return copy_list
    return node


def _line(problem: str) -> int:
    """The line a problem's text starts with (`FILE:LINE: ...`), to merge the passes in file order."""
    number = problem.split(": ", 1)[0].rsplit(":", 1)[-1]
    return int(number) if number.isdigit() else 0


def read_world(home_file: Path, kinds: dict[str, type[MechanismKind]]) -> World:
    """The home file and the files it includes, checked; HomeFileError lists every problem."""
    return _Reader(home_file, kinds).read()


__all__ = ["HOME_FORMAT", "RGBA", "XY", "XYZ", "Declaration", "Entry", "FloorSpec", "Fraction",
           "HomeFile", "HomeFileError", "IncludedFile", "Positive", "PoseSpec", "RoomSpec", "Size2",
           "Size3", "TopEntry", "WallSpec", "World", "include_problem", "params_model", "read_world"]
