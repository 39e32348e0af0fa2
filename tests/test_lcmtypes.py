"""The committed Python types are exactly what lcm-gen makes of lcmtypes/*.lcm."""
from __future__ import annotations

import filecmp
import json
import subprocess
import sys
from pathlib import Path

import lcmtypes
import pytest
from rosco.channels import MAX_CHANNEL_LENGTH, all_channels, types_by_fingerprint
from rosco.paths import lcm_tool

TYPES_DIR = Path(lcmtypes.__file__).parent


def test_regenerating_the_python_types_gives_identical_files(tmp_path: Path):
    sources = sorted(TYPES_DIR.glob("*.lcm"))
    subprocess.run([str(lcm_tool("lcm-gen")), "-p", "--ppath", str(tmp_path), *map(str, sources)], check=True)
    fresh = sorted(p.name for p in (tmp_path / "lcmtypes").glob("*.py"))
    committed = sorted(p.name for p in TYPES_DIR.glob("*.py"))
    assert fresh == committed, "run `make lcmtypes` and commit the result"
    _, mismatch, errors = filecmp.cmpfiles(tmp_path / "lcmtypes", TYPES_DIR, fresh, shallow=False)
    assert not mismatch and not errors, f"stale generated files {mismatch}: run `make lcmtypes`"


def test_every_registered_channel_has_a_generated_type_and_a_legal_name():
    known = set(types_by_fingerprint().values())
    for channel in all_channels():
        assert channel.type in known
        assert len(channel.name) <= MAX_CHANNEL_LENGTH


def test_types_round_trip_and_refuse_other_fingerprints():
    msg = lcmtypes.joint_state_t()
    msg.n, msg.name, msg.position = 2, ["a", "b"], [0.5, -1.0]
    msg.velocity, msg.effort = [0.0, 0.0], [1.0, 2.0]
    back = lcmtypes.joint_state_t.decode(msg.encode())
    assert list(back.name) == ["a", "b"] and list(back.position) == [0.5, -1.0]
    with pytest.raises(ValueError):
        lcmtypes.odometry_t.decode(msg.encode())


def test_channels_command_lists_every_channel_as_json():
    out = subprocess.run([sys.executable, "-m", "rosco.cli", "channels", "--json"],
                         capture_output=True, text=True, check=True).stdout
    rows = json.loads(out)
    assert {r["channel"] for r in rows} == {c.name for c in all_channels()}
    ping_status = next(r for r in rows if r["channel"] == "actions/ping/status")
    assert ping_status["type"] == "lcmtypes.goal_status_array_t"
    assert ping_status["publisher"] == "diagnostics" and ping_status["rate_hz"] == 10.0
