"""The hardened YAML loader: every refusal is one line naming the file, the line and the problem,
hostile documents are refused fast and in bounded memory, and good files keep their lines."""
from __future__ import annotations

import time
import tracemalloc
from pathlib import Path

import pytest
import yaml

from rosco.errors import UserError
from rosco.yamlfile import MAX_BYTES, MAX_DEPTH, MAX_NODES, LineDict, LineList, YamlFileError, load, loads


def refusal(tmp_path: Path, content: str | bytes, **kwargs: object) -> tuple[Path, str]:
    """Writes the file, loads it, and returns the single line it is refused with."""
    path = tmp_path / "f.yaml"
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_bytes(content)
    with pytest.raises(YamlFileError) as err:
        load(path, **kwargs)
    message = str(err.value)
    assert "\n" not in message and err.value.problems == [message]
    return path, message


def fast_and_small(make: object) -> None:
    """Refused within a second, peaking below 20 MB (of Python allocations) while at it."""
    tracemalloc.start()
    started = time.perf_counter()
    try:
        with pytest.raises(YamlFileError):
            make()  # type: ignore[operator]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - started < 1.0
    assert peak < 20 * 2**20, peak


def test_a_normal_file_loads_with_its_lines(tmp_path: Path) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text("# a comment\nname: demo\nstates:\n  wait:\n    block: sleep\n"
                    "    params: {seconds: 2}\nlist:\n  - a\n  -\n    b: 1\n")
    data = load(path)
    assert data == {"name": "demo", "states": {"wait": {"block": "sleep", "params": {"seconds": 2}}},
                    "list": ["a", {"b": 1}]}
    assert isinstance(data, LineDict) and data.line == 2
    assert data.key_lines == {"name": 2, "states": 3, "list": 7}
    assert data["states"]["wait"].key_lines == {"block": 5, "params": 6}
    assert data["states"]["wait"]["params"].key_lines == {"seconds": 6}
    assert isinstance(data["list"], LineList) and data["list"].item_lines == [8, 10]
    assert data["list"][1].line == 10


def test_text_bytes_and_a_bom_load_the_same() -> None:
    text = "a: [1, 2]\nb: ü\n"
    assert loads(text, "t") == loads(text.encode(), "t") == loads("\ufeff" + text, "t")
    assert loads(text.encode("utf-8-sig"), "t")["b"] == "ü"


def test_the_error_is_a_user_error_and_a_yaml_error() -> None:
    with pytest.raises(UserError):
        loads("a: [", "t")
    with pytest.raises(yaml.YAMLError):  # callers that catch PyYAML's errors keep working
        loads("a: [", "t")


def test_duplicate_key_three_levels_deep(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "top:\n  middle:\n    bottom:\n      seconds: 1\n"
                                      "      other: 2\n      seconds: 3\n")
    assert message == (f"{path}:6: key 'seconds' appears twice in the same mapping (lines 4 and "
                       f"6); keep only one")


def test_a_parameter_given_twice(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "states:\n  wait:\n    block: sleep\n"
                                      "    params: {seconds: 1, seconds: 2}\n")
    assert message.startswith(f"{path}:4: key 'seconds' appears twice") and "lines 4 and 4" in message


def test_a_top_level_key_given_twice(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "name: a\nstart: x\nname: b\n")
    assert message.startswith(f"{path}:3: key 'name' appears twice") and "(lines 1 and 3)" in message


def test_merge_keys_may_be_overridden() -> None:
    """A `<<:` merge gives defaults; overriding one of them is not a duplicate."""
    data = loads("base: &b {x: 1, y: 2}\nuse:\n  <<: *b\n  x: 3\n", "t")
    assert data["use"] == {"x": 3, "y": 2}


def test_not_utf8(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, b"a: 1\nb: 2\nc: caf\xe9\n")
    assert message == f"{path}:3: byte 0xe9 at byte offset 16 is not UTF-8; save the file as UTF-8"


def test_utf16_is_named(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "a: 1\n".encode("utf-16"))
    assert message == f"{path}:1: the file is UTF-16 text; save it as UTF-8"


def test_nul_bytes_mean_a_binary_file(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, b"a: 1\nb: \x00\x01\x02\n")
    assert message.startswith(f"{path}:2: a NUL byte at byte offset 8: this is a binary file")
    with pytest.raises(YamlFileError, match=r"^text:2: a NUL byte at character offset 8"):
        loads("a: 1\nb: \0\n", "text")


def test_control_characters(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "a: 1\nb: bell\x07\n")
    assert message.startswith(f"{path}:2: character U+0007 is a control character")


def test_empty_file(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "")
    assert message == f"{path}:1: the file is empty; write a mapping of 'key: value' lines"
    path, message = refusal(tmp_path, "\n  \n", expect="a behavior", require_mapping=False)
    assert message == f"{path}:1: the file is empty; write a behavior"


def test_comment_only_file(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "# name: demo\n\n   # states: {}\n")
    assert message.startswith(f"{path}:1: the file has only comments, no data; write ")


def test_top_level_list(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "# processes\n\n- a\n- b\n", expect="a launch set")
    assert message == f"{path}:3: the top level is a list, not a mapping; write a launch set"
    assert load(path, require_mapping=False) == ["a", "b"]
    _, message = refusal(tmp_path, "just text\n")
    assert "the top level is text, not a mapping" in message


def test_a_3_mb_file_is_refused_unread(tmp_path: Path) -> None:
    content = "".join(f"key{i}: {'x' * 60}\n" for i in range(48_000))
    assert len(content) > 3 * 2**20 > MAX_BYTES
    started = time.perf_counter()
    path, message = refusal(tmp_path, content)
    assert time.perf_counter() - started < 1.0
    assert message.startswith(f"{path}:1: the file is 3.2 MB, more than the 2 MB")
    fast_and_small(lambda: loads(content, "text"))


def test_10000_deep_flow_nesting() -> None:
    text = "a: " + "[" * 10_000 + "]" * 10_000 + "\n"
    with pytest.raises(YamlFileError, match=rf"^deep.yaml:1: nesting is deeper than {MAX_DEPTH} levels"):
        loads(text, "deep.yaml")
    fast_and_small(lambda: loads(text, "deep.yaml"))
    fast_and_small(lambda: loads("{a: " * 100_000 + "1" + "}" * 100_000, "deep.yaml"))


def test_deep_block_mapping(tmp_path: Path) -> None:
    levels = 2 * MAX_DEPTH
    content = "".join(f"{'  ' * i}level{i}:\n" for i in range(levels)) + "  " * levels + "leaf: 1\n"
    path, message = refusal(tmp_path, content)
    # Line n opens the mapping of depth n + 1: the first too deep is on line MAX_DEPTH + 1.
    assert message == f"{path}:{MAX_DEPTH + 1}: nesting is deeper than {MAX_DEPTH} levels; flatten the data"
    fast_and_small(lambda: loads("- " * 100_000 + "x\n", "list.yaml"))


def test_nesting_up_to_the_bound_loads() -> None:
    data = loads("a: " + "[" * (MAX_DEPTH - 1) + "1" + "]" * (MAX_DEPTH - 1), "t")
    for _ in range(MAX_DEPTH - 1):
        data = data[0] if isinstance(data, list) else data["a"]
    assert data == [1]


BILLION_LAUGHS = "lol0: &lol0 lol\n" + "".join(
    f"lol{i}: &lol{i} [{', '.join([f'*lol{i - 1}'] * 9)}]\n" for i in range(1, 10))


def test_billion_laughs(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, BILLION_LAUGHS)
    # Up to lol5 (9 x lol4, 66,430 nodes) aliases add 74,682 nodes; lol6's first alias tips it.
    assert message.startswith(f"{path}:7: aliases expand the document by more than {MAX_NODES:,} "
                              f"nodes ('*lol5' alone is 66,430): an alias bomb?")
    fast_and_small(lambda: loads(BILLION_LAUGHS, "lol.yaml"))


def test_a_few_aliases_are_fine() -> None:
    data = loads("base: &b {x: 1}\nsame: *b\nlist: [*b, *b]\n", "t")
    assert data["same"] == data["list"][1] == {"x": 1}


def test_aliases_cannot_deepen_past_the_bound() -> None:
    text = "a: &a " + "[" * 40 + "]" * 40 + "\nb: " + "[" * 30 + "*a" + "]" * 30 + "\n"
    with pytest.raises(YamlFileError, match=r"^t:2: alias '\*a' makes the nesting deeper than"):
        loads(text, "t")


def test_a_recursive_alias() -> None:
    with pytest.raises(YamlFileError, match=r"^t:2: alias '\*me' is inside the node its anchor names"):
        loads("a: &me\n  - *me\n", "t")


def test_syntax_error(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "name: t\nlist: [a, b\nother: 1\n")
    assert message.startswith(f"{path}:3: not valid YAML: did not find expected ',' or ']' "
                              f"(while parsing a flow sequence that starts at line 2)")
    assert message.endswith("; fix the syntax at that line")


def test_a_list_as_a_key(tmp_path: Path) -> None:
    path, message = refusal(tmp_path, "a: 1\n? [x, y]\n: 2\n")
    assert message.startswith(f"{path}:2: a key must be a plain word, not a list or a mapping")


def test_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(YamlFileError, match=r"nope.yaml: cannot read the file: No such file"):
        load(tmp_path / "nope.yaml")
