"""`rosco log record|play|show`: LCM logs of our bus, recorded, replayed and read.

record and play run the lcm wheel's lcm-logger and lcm-logplayer on the bus URL
every process uses, one per port (the sensor streams travel on ports of their own,
rosco.channels.STREAM_PORTS): record merges what the loggers wrote into one log by
time, play starts one player per port that the log has channels of. show decodes
events with the channel registry (then by fingerprint), so a log can be read without
Java or lcm-spy. Channel regexes match whole channel names in all three.
"""
from __future__ import annotations

import argparse
import heapq
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import lcm

import lcmtypes
from rosco.bus import lcm_url, stream_url
from rosco.channels import by_name, port_offset, ports_in_use, types_by_fingerprint
from rosco.errors import UserError
from rosco.paths import lcm_tool

LOG_SYNC_WORD = b"\xed\xa1\xda\x01"  # every LCM log event starts with it, big-endian
TEXT_LIST_ITEMS = 8  # longer arrays are cut in text output (never in --json)
FORWARD_DELAY_S = 0.5  # how long a stop signal to `rosco log` waits before it is passed on

# Action envelopes carry their typed goal/feedback/result LCM-encoded in a byte field.
PAYLOAD_FIELDS: dict[type, str] = {
    lcmtypes.action_goal_t: "goal",
    lcmtypes.action_feedback_t: "feedback",
    lcmtypes.action_result_t: "result",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("log", help="record, replay and read LCM logs of the bus")
    actions = p.add_subparsers(dest="log_command", metavar="ACTION", required=True)

    rec = actions.add_parser("record", help="record the bus to an LCM log file until Ctrl-C")
    rec.add_argument("file", type=Path, metavar="FILE")
    rec.add_argument("--channels", metavar="REGEX", help="record only channels whose whole name matches")
    rec.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    rec.set_defaults(func=record)

    play = actions.add_parser("play", help="publish a log's events on the bus again, with their timing")
    play.add_argument("file", type=Path, metavar="FILE")
    play.add_argument("--speed", type=float, default=1.0, metavar="X", help="playback speed factor (default 1)")
    play.add_argument("--channels", metavar="REGEX", help="play only channels whose whole name matches")
    play.set_defaults(func=play_log)

    show = actions.add_parser("show", help="print a log's events decoded, or a per-channel summary")
    show.add_argument("file", type=Path, metavar="FILE")
    show.add_argument("--channel", "--channels", dest="channel", metavar="REGEX",
                      help="only channels whose whole name matches")
    show.add_argument("--limit", type=int, metavar="N", help="print at most N events")
    show.add_argument("--json", action="store_true",
                      help="JSON: one object per event per line (type and fields null when undecodable); "
                           "with --summary, one object")
    show.add_argument("--summary", action="store_true", help="per channel: count, type, rate, bytes")
    show.set_defaults(func=show_log)


def record(args: argparse.Namespace) -> int:
    path: Path = args.file
    if path.is_dir():
        raise UserError(f"{path} is a directory; give a file name for the log")
    if path.exists() and not args.force:
        raise UserError(f"{path} already exists; pass --force to overwrite it")
    if not path.parent.is_dir():
        raise UserError(f"cannot record to {path}: directory {path.parent} does not exist")
    url = lcm_url()
    options = []
    if args.channels:
        _channel_pattern(args.channels)  # a bad regex fails here, not inside lcm-logger
        options.append(f"--channel=(?:{args.channels})")  # lcm-logger anchors it as ^...$
    parts = {offset: _part_path(path, offset) for offset in ports_in_use() if offset}
    commands = [[str(lcm_tool("lcm-logger")), f"--lcm-url={url}", *options, *(["--force"] if args.force else []),
                 str(path)]]
    commands += [[str(lcm_tool("lcm-logger")), f"--lcm-url={stream_url(url, offset)}", *options, "--force",
                  str(part)] for offset, part in parts.items()]
    print(f"recording {url} to {path}; Ctrl-C to stop", file=sys.stderr)
    try:
        return _run_until_signal(commands)
    finally:
        _merge_parts(path, list(parts.values()))


def _part_path(path: Path, offset: int) -> Path:
    return path.with_name(f".{path.name}.port{offset}")


def _merge_parts(path: Path, parts: list[Path]) -> None:
    """Folds the stream ports' logs into the main one, by time; written aside and renamed,
    so a crash leaves the old main log whole."""
    parts = [part for part in parts if part.exists()]
    if any(part.stat().st_size for part in parts) and path.exists():
        merged = path.with_name(f".{path.name}.merging")
        sources = [lcm.EventLog(str(p), "r") for p in [path, *parts]]
        out = lcm.EventLog(str(merged), "w", overwrite=True)
        try:
            # Generators, not the logs: heapq.merge iterates its last source anew, and
            # EventLog.__iter__ seeks back to the start.
            for event in heapq.merge(*((e for e in source) for source in sources), key=lambda e: e.timestamp):
                out.write_event(event.timestamp, event.channel, event.data)
        finally:
            out.close()
            for source in sources:
                source.close()
        with merged.open("rb+") as f:
            os.fsync(f.fileno())
        merged.replace(path)
    for part in parts:
        part.unlink()


def play_log(args: argparse.Namespace) -> int:
    path: Path = args.file
    _require_log(path)
    if not args.speed > 0:
        raise UserError(f"--speed must be above 0, not {args.speed:g}")
    if path.stat().st_size == 0:
        print(f"{path} has no events", file=sys.stderr)
        return 0
    wanted = _channel_pattern(args.channels) if args.channels else None
    by_port: dict[int, list[str]] = {}
    for channel in sorted({event.channel for event in _read_events(path)}):
        if wanted is None or wanted.fullmatch(channel):
            by_port.setdefault(port_offset(channel), []).append(channel)
    if not by_port:
        print(f"{path} has no events on channels matching {args.channels!r}", file=sys.stderr)
        return 0
    url = lcm_url()
    return _run_until_signal([
        [str(lcm_tool("lcm-logplayer")), f"--lcm-url={stream_url(url, offset)}", f"--speed={args.speed}",
         f"--regexp=^(?:{'|'.join(re.escape(c) for c in channels)})$", str(path)]
        for offset, channels in sorted(by_port.items())])


def show_log(args: argparse.Namespace) -> int:
    path: Path = args.file
    _require_log(path)
    pattern = _channel_pattern(args.channel) if args.channel else None
    if args.limit is not None and args.limit < 0:
        raise UserError(f"--limit must be 0 or more, not {args.limit}")
    decoder = Decoder()
    if args.summary:
        summary = summarize(path, decoder, pattern)
        print(json.dumps(summary, indent=2) if args.json else _summary_text(summary))
        return 0
    printed = 0
    for event in describe_events(path, decoder, pattern):
        if args.limit is not None and printed >= args.limit:
            break
        print(json.dumps(event) if args.json else _event_text(event))
        printed += 1
    return 0


class Decoder:
    """Decodes an event by its channel's registered type, else by the fingerprint it starts with."""

    def __init__(self) -> None:
        self._channel_types = {name: channel.type for name, channel in by_name().items()}
        self._by_fingerprint = types_by_fingerprint()

    def decode(self, channel: str | None, data: bytes) -> Any | None:
        """The decoded message, or None when no known type decodes the bytes."""
        for msg_type in (self._channel_types.get(channel), self._by_fingerprint.get(data[:8])):
            if msg_type is None:
                continue
            try:
                return msg_type.decode(data)
            except Exception:  # any decoder failure means "not this type"
                continue
        return None

    def to_plain(self, value: Any) -> Any:
        """JSON-ready fields: structs as dicts, byte arrays by length, envelope payloads decoded."""
        if hasattr(value, "_get_packed_fingerprint"):
            fields = {name: self.to_plain(getattr(value, name)) for name in value.__slots__}
            payload_field = PAYLOAD_FIELDS.get(type(value))
            if payload_field:
                fields[payload_field] = self._payload(getattr(value, payload_field))
            return fields
        if isinstance(value, (bytes, bytearray)):
            return Note(f"<{len(value)} bytes>")
        if isinstance(value, (list, tuple)):
            return [self.to_plain(item) for item in value]
        if isinstance(value, float) and not math.isfinite(value):
            return Note(str(value))  # strict JSON has no NaN or Infinity
        return value

    def _payload(self, data: bytes) -> Any:
        if not data:
            return Note("<0 bytes>")
        msg = self.decode(None, data)
        if msg is None:
            return Note(f"<undecodable, {len(data)} bytes>")
        return {"type": type_name(type(msg)), "fields": self.to_plain(msg)}


class Note(str):
    """A description standing in for a value (byte arrays, undecodable data): printed unquoted."""


def type_name(msg_type: type) -> str:
    return f"lcmtypes.{msg_type.__name__}"


def describe_events(path: Path, decoder: Decoder, pattern: re.Pattern | None = None) -> Iterator[dict]:
    """Each matching event as a dict; t is seconds since the log's first event."""
    first_utime: int | None = None
    for event in _read_events(path):
        if first_utime is None:
            first_utime = event.timestamp
        if pattern and not pattern.fullmatch(event.channel):
            continue
        msg = decoder.decode(event.channel, event.data)
        yield {
            "t": round((event.timestamp - first_utime) / 1e6, 6),
            "utime": event.timestamp,
            "channel": event.channel,
            "type": type_name(type(msg)) if msg is not None else None,
            "size": len(event.data),
            "fields": decoder.to_plain(msg) if msg is not None else None,
        }


@dataclass
class _ChannelStats:
    count: int = 0
    bytes: int = 0
    first_utime: int = 0
    last_utime: int = 0
    types: set[str] = field(default_factory=set)


def summarize(path: Path, decoder: Decoder, pattern: re.Pattern | None = None) -> dict:
    """Per channel: how many events, of which types, at what rate (events between first and last)."""
    stats: dict[str, _ChannelStats] = {}
    first_utime = last_utime = None
    events = 0
    for event in _read_events(path):
        if pattern and not pattern.fullmatch(event.channel):
            continue
        events += 1
        if first_utime is None:
            first_utime = event.timestamp
        last_utime = event.timestamp
        s = stats.setdefault(event.channel, _ChannelStats(first_utime=event.timestamp))
        s.count += 1
        s.bytes += len(event.data)
        s.last_utime = event.timestamp
        msg = decoder.decode(event.channel, event.data)
        s.types.add(type_name(type(msg)) if msg is not None else "<undecodable>")
    channels = []
    for name in sorted(stats):
        s = stats[name]
        span_s = (s.last_utime - s.first_utime) / 1e6
        channels.append({"channel": name, "types": sorted(s.types), "count": s.count,
                         "rate_hz": round((s.count - 1) / span_s, 3) if s.count > 1 and span_s > 0 else None,
                         "bytes": s.bytes})
    duration_s = (last_utime - first_utime) / 1e6 if events else 0.0
    return {"file": str(path), "events": events, "duration_s": round(duration_s, 6), "channels": channels}


def _read_events(path: Path) -> Iterator[lcm.Event]:
    log = lcm.EventLog(str(path), "r")
    try:
        yield from log
    finally:
        log.close()


def _require_log(path: Path) -> None:
    """A clear error for what lcm tools would report badly: a missing file or one that is not a log."""
    if not path.exists():
        raise UserError(f"{path}: no such file")
    if not path.is_file():
        raise UserError(f"{path} is not a file")
    with path.open("rb") as f:
        head = f.read(len(LOG_SYNC_WORD))
    if head and head != LOG_SYNC_WORD:  # an empty file is a log of nothing, as lcm-logger leaves it
        raise UserError(f"{path} is not an LCM log (it does not start with an LCM event header)")


def _channel_pattern(regex: str) -> re.Pattern:
    try:
        return re.compile(regex)
    except re.error as err:
        raise UserError(f"channel regex {regex!r} is not valid: {err}") from None


def _run_until_signal(commands: list[list[str]]) -> int:
    """Runs lcm tools in our process group; SIGINT/SIGTERM are passed on so they close their files.

    Stopping by signal is the normal end of a recording, so it exits 0. A Ctrl-C reaches the
    whole group, the tool included, so the signal is passed on only if the tool is still running
    a moment later (a signal sent to this process alone): a second SIGINT while lcm-logger shuts
    down killed it with SIGPIPE (regression test in tests/test_logs.py).
    """
    stop_requested = False
    children: list[subprocess.Popen] = []

    def forward_if_still_running(signum: int) -> None:
        for child in children:
            if child.poll() is None:
                child.send_signal(signum)

    def forward(signum: int, _frame: object) -> None:
        nonlocal stop_requested
        stop_requested = True
        timer = threading.Timer(FORWARD_DELAY_S, forward_if_still_running, (signum,))
        timer.daemon = True
        timer.start()

    previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        for cmd in commands:
            children.append(subprocess.Popen(cmd))
            if stop_requested:  # a signal came before this child existed
                children[-1].terminate()
        codes = [child.wait() for child in children]
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for child in children:
            if child.poll() is None:
                child.kill()
                child.wait()
    failed = [code for code in codes if not (code == 0 or stop_requested and code in (-signal.SIGINT, -signal.SIGTERM))]
    if not failed:
        return 0
    return failed[0] if failed[0] >= 0 else 128 - failed[0]


def _event_text(event: dict) -> str:
    what = (f"{event['type']}  {_text(event['fields'])}" if event["type"]
            else f"<undecodable, {event['size']} bytes>")
    return f"+{event['t']:.6f}s  {event['channel']}  {what}"


def _summary_text(summary: dict) -> str:
    rows = [(c["channel"], ", ".join(c["types"]), str(c["count"]),
             "-" if c["rate_hz"] is None else f"{c['rate_hz']:g} Hz", str(c["bytes"])) for c in summary["channels"]]
    header = ("CHANNEL", "TYPE", "COUNT", "RATE", "BYTES")
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]
    lines = [f"{summary['file']}: {summary['events']} events on {len(rows)} channels "
             f"over {summary['duration_s']:.3f} s"]
    for row in [header, *rows]:
        lines.append("  ".join([row[0].ljust(widths[0]), row[1].ljust(widths[1]),
                                *(cell.rjust(width) for cell, width in zip(row[2:], widths[2:]))]))
    return "\n".join(lines)


def _text(value: Any) -> str:
    """Compact one-line rendering of plain fields: {a: 1, b: "x", c: [1, 2, ... +98 more]}."""
    if isinstance(value, Note):
        return str(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{key}: {_text(item)}" for key, item in value.items()) + "}"
    if isinstance(value, list):
        items = [_text(item) for item in value[:TEXT_LIST_ITEMS]]
        if len(value) > TEXT_LIST_ITEMS:
            items.append(f"... +{len(value) - TEXT_LIST_ITEMS} more")
        return "[" + ", ".join(items) + "]"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    return repr(value)
