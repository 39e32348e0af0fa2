"""The `rosco` command: each part registers its commands; a command loads only its own part."""
from __future__ import annotations

import subprocess
import sys
from importlib.metadata import entry_points

from rosco.cli import COMMAND_GROUP, build_parser

PROBE = ("import sys; from rosco.cli import build_parser; build_parser({argv!r}); "
         "print(sorted({{m.split('.')[0] for m in sys.modules}} & {{'executive', 'services', 'benchmarks', 'app'}}))")


def loaded_parts(argv: list[str]) -> str:
    done = subprocess.run([sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_every_entry_names_a_command_its_module_adds():
    parser_commands = set(build_parser([])._subparsers._group_actions[0].choices)
    assert {entry.name for entry in entry_points(group=COMMAND_GROUP)} == parser_commands


def test_a_backbone_command_loads_no_part_above_the_backbone():
    assert loaded_parts(["channels", "--json"]) == "[]"
    assert loaded_parts(["validate", "x.yaml"]) == "['executive']"
    assert loaded_parts(["--help"]) == "['app', 'benchmarks', 'executive', 'services']"
