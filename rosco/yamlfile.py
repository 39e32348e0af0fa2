"""The one way product YAML is read: safe, bounded, and every problem a line a person can act on.

`load(path)` / `loads(text, source)` give `yaml.safe_load` data (no arbitrary objects) whose
mappings (LineDict) and sequences (LineList) know their lines and their keys' or items' lines,
so a checker can say "file:12: state 'grasp': field ...". Anything else raises YamlFileError,
one line `FILE:LINE: problem; what to do`:

- bytes that are not UTF-8 text: binary (NUL bytes), UTF-16, invalid UTF-8, control characters;
- an empty or comment-only file, and (`require_mapping`) a top level that is not a mapping;
- a key given twice in a mapping, at any depth (YAML says keys are unique; PyYAML keeps the
  last one silently), and keys that are lists or mappings;
- hostile documents, refused before they cost time or memory: more than MAX_BYTES, nesting
  deeper than MAX_DEPTH, aliases that add more than MAX_NODES nodes once expanded ("billion
  laughs": what a consumer walking the data would visit) or that refer to themselves. These
  are checked on the parser's event stream, which is iterative, with memoised alias sizes,
  before PyYAML's composer (recursive: a deep document would raise RecursionError) runs;
- YAML syntax errors, in `yaml_problem`'s words.

LibYAML (CSafeLoader) parses when PyYAML has it, which its wheels do.
"""
from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from rosco.errors import UserError

MAX_BYTES = 2 * 1024 * 1024
MAX_DEPTH = 64
MAX_NODES = 100_000
DEFAULT_EXPECT = "a mapping of 'key: value' lines"

# YAML 1.1's printable characters (tab, newlines, and no C0/C1 controls, surrogates or U+FFFE/F).
_NOT_PRINTABLE = re.compile("[^\t\n\r\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_MERGE_TAG = "tag:yaml.org,2002:merge"
_TOO_DEEP = f"nesting is deeper than {MAX_DEPTH} levels; flatten the data"


class YamlFileError(UserError, yaml.YAMLError):
    """A YAML file that cannot be used, said in one line `FILE:LINE: problem; what to do`.

    It is a yaml.YAMLError too, so callers that catch PyYAML's errors keep working.
    """

    def __init__(self, message: str) -> None:
        self.problems = [message]
        super().__init__(message)


class LineDict(dict):
    """A mapping that remembers the line of each key (1-based) and of itself."""

    line: int = 0
    key_lines: dict[Any, int]


class LineList(list):
    """A sequence that remembers the line of each item (1-based) and of itself."""

    line: int = 0
    item_lines: list[int]


_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class LineLoader(_SAFE_LOADER):
    """A safe loader whose mappings and sequences carry line numbers; refuses duplicate keys."""


class _Refusal(yaml.YAMLError):
    """A problem found while loading, at a line; load() adds the source."""

    def __init__(self, line: int, message: str) -> None:
        self.line, self.message = line, message
        super().__init__(message)


def _construct_mapping(loader: LineLoader, node: yaml.MappingNode) -> LineDict:
    own = sum(key.tag != _MERGE_TAG for key, _ in node.value)
    loader.flatten_mapping(node)  # merged pairs first: the mapping's own keys may override them
    first_own = len(node.value) - own
    mapping = LineDict()
    mapping.line, mapping.key_lines = node.start_mark.line + 1, {}
    own_lines: dict[Any, int] = {}
    for index, (key_node, value_node) in enumerate(node.value):
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        try:
            hash(key)
        except TypeError:
            raise _Refusal(line, "a key must be a plain word, not a list or a mapping; write "
                                 "the key as text") from None
        if index >= first_own:
            if key in own_lines:
                raise _Refusal(line, f"key {key!r} appears twice in the same mapping (lines "
                                     f"{own_lines[key]} and {line}); keep only one")
            own_lines[key] = line
        mapping[key] = loader.construct_object(value_node, deep=True)
        mapping.key_lines[key] = line
    return mapping


def _construct_sequence(loader: LineLoader, node: yaml.SequenceNode) -> LineList:
    items = LineList(loader.construct_object(child, deep=True) for child in node.value)
    items.line = node.start_mark.line + 1
    items.item_lines = [child.start_mark.line + 1 for child in node.value]
    return items


LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def yaml_problem(path: Path | str, err: yaml.YAMLError) -> str:
    """One line for a PyYAML error: where, what, and to fix the syntax there."""
    if isinstance(err, YamlFileError):
        return str(err)
    mark = getattr(err, "problem_mark", None)
    where = f"{path}:{mark.line + 1}" if mark is not None else str(path)
    problem = getattr(err, "problem", None) or str(err)
    context = getattr(err, "context", None)
    context_mark = getattr(err, "context_mark", None)
    if context and context_mark is not None:
        context += f" that starts at line {context_mark.line + 1}"
    detail = f"{problem} ({context})" if context else problem
    return f"{where}: not valid YAML: {detail}; fix the syntax at that line"


def load(path: Path | str, *, require_mapping: bool = True, expect: str = DEFAULT_EXPECT) -> Any:
    """The file's data with line numbers, or YamlFileError.

    `expect` says what the file should hold, for the empty / not-a-mapping messages
    (e.g. "a launch set: a mapping with 'name' and 'processes'").
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise YamlFileError(_too_big(path, size))
        with path.open("rb") as stream:
            raw = stream.read(MAX_BYTES + 1)
    except OSError as err:
        raise YamlFileError(f"{path}: cannot read the file: {err.strerror or err}; check the path "
                            f"and its permissions") from None
    return loads(raw, path, require_mapping=require_mapping, expect=expect)


def loads(text: str | bytes, source: Path | str, *, require_mapping: bool = True,
          expect: str = DEFAULT_EXPECT) -> Any:
    """Like load(), for text from elsewhere (LCM, tests); `source` names it in messages."""
    if isinstance(text, bytes):
        text = _decode(text, source)
    else:
        size = len(text.encode("utf-8", "surrogatepass")) if len(text) > MAX_BYTES // 4 else 0
        if size > MAX_BYTES:
            raise YamlFileError(_too_big(source, size))
        nul = text.find("\0")
        if nul >= 0:
            raise YamlFileError(_binary(source, text.count("\n", 0, nul) + 1,
                                        f"character offset {nul}"))
    text = text.removeprefix("\ufeff")
    bad = _NOT_PRINTABLE.search(text)
    if bad:
        raise YamlFileError(f"{source}:{text.count(chr(10), 0, bad.start()) + 1}: character "
                            f"U+{ord(bad.group()):04X} is a control character, not allowed in "
                            f"YAML; remove it or write it as an escape in a double-quoted string")
    try:
        if _check_shape(text) == 0:
            what = "is empty" if not text.strip() else "has only comments, no data"
            raise _Refusal(1, f"the file {what}; write {expect}")
        data = yaml.load(text, Loader=LineLoader)
    except _Refusal as err:
        raise YamlFileError(f"{source}:{err.line}: {err.message}") from None
    except yaml.YAMLError as err:
        raise YamlFileError(yaml_problem(source, err)) from None
    if require_mapping and not isinstance(data, LineDict):
        line = getattr(data, "line", 0) or _first_content_line(text)
        raise YamlFileError(f"{source}:{line}: the top level is {_kind(data)}, not a mapping; "
                            f"write {expect}")
    return data


def _too_big(source: Path | str, size: int) -> str:
    return (f"{source}:1: the file is {size / 2**20:.1f} MB, more than the {MAX_BYTES // 2**20} MB "
            f"a YAML file may have; split it, or keep bulk data in another format")


def _binary(source: Path | str, line: int, where: str) -> str:
    return (f"{source}:{line}: a NUL byte at {where}: this is a binary file, not YAML text; give "
            f"the path of a YAML text file")


def _decode(raw: bytes, source: Path | str) -> str:
    if len(raw) > MAX_BYTES:
        raise YamlFileError(_too_big(source, len(raw)))
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise YamlFileError(f"{source}:1: the file is UTF-16 text; save it as UTF-8")
    nul = raw.find(b"\0")
    if nul >= 0:
        raise YamlFileError(_binary(source, raw.count(b"\n", 0, nul) + 1, f"byte offset {nul}"))
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw.count(b"\n", 0, err.start) + 1
        raise YamlFileError(f"{source}:{line}: byte 0x{raw[err.start]:02x} at byte offset "
                            f"{err.start} is not UTF-8; save the file as UTF-8") from None


def _check_shape(text: str) -> int:
    """The number of nodes written in the text; refuses too deep and alias-bomb documents.

    Every node's expanded size and height are computed once (an alias reuses its anchor's),
    so the check costs one pass over the events however much the aliases would expand, and
    stops at the alias that brings the expansion over MAX_NODES.
    """
    stack: list[list[Any]] = []                 # open collections: [size, height, anchor]
    sizes: dict[str, tuple[int, int]] = {}      # anchor -> (expanded size, height)
    written = added = 0                         # nodes in the text, nodes aliases add
    for event in _events(text):
        line = event.start_mark.line + 1
        if isinstance(event, yaml.CollectionStartEvent):
            written += 1
            if len(stack) >= MAX_DEPTH:
                raise _Refusal(line, _TOO_DEEP)
            stack.append([1, 0, event.anchor])
            continue
        if isinstance(event, yaml.CollectionEndEvent):
            size, height, anchor = stack.pop()
            height += 1
        elif isinstance(event, yaml.ScalarEvent):
            written += 1
            size, height, anchor = 1, 0, event.anchor
        elif isinstance(event, yaml.AliasEvent):
            name, anchor = event.anchor, None
            if any(frame[2] == name for frame in stack):
                raise _Refusal(line, f"alias '*{name}' is inside the node its anchor names, a "
                                     f"loop; copy the data instead of the alias")
            size, height = sizes.get(name, (1, 0))  # undefined: the composer says so
            if len(stack) + height > MAX_DEPTH:
                raise _Refusal(line, f"alias '*{name}' makes the nesting deeper than "
                                     f"{MAX_DEPTH} levels; flatten the data")
            added += size - 1
            if added > MAX_NODES:
                raise _Refusal(line, f"aliases expand the document by more than {MAX_NODES:,} "
                                     f"nodes ('*{name}' alone is {size:,}): an alias bomb? write "
                                     f"the data out or use fewer aliases")
        else:
            continue
        if anchor is not None:
            sizes[anchor] = (size, height)
        if stack:
            stack[-1][0] += size
            stack[-1][1] = max(stack[-1][1], height)
    return written


def _events(text: str) -> Iterator[yaml.Event]:
    """The parser's events; LibYAML's own flow-depth limit said as ours (it scans ahead)."""
    try:
        yield from yaml.parse(text, Loader=_SAFE_LOADER)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        if "maximum nesting depth" in str(getattr(err, "problem", "")) and mark is not None:
            raise _Refusal(mark.line + 1, _TOO_DEEP) from None
        raise


def _first_content_line(text: str) -> int:
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.lstrip().startswith(("#", "---", "%")):
            return number
    return 1


def _kind(value: Any) -> str:
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "null (no data)"
    return "text" if isinstance(value, str) else f"the value {value!r}"


__all__ = ["DEFAULT_EXPECT", "MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "LineDict", "LineList",
           "LineLoader", "YamlFileError", "load", "loads", "yaml_problem"]
