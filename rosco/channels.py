"""The one registry of LCM channels: who publishes what, of which type, how often.

`rosco channels` prints it; `rosco log show` decodes by it; the fuzz test sends
garbage to every channel a process subscribes to. A process that adds a channel
adds it here.
"""
from __future__ import annotations

from dataclasses import dataclass

import lcmtypes

MAX_CHANNEL_LENGTH = 63  # LCM's limit


@dataclass(frozen=True)
class Channel:
    name: str
    type: type
    publisher: str
    rate_hz: float | None  # None: on event
    subscribers: tuple[str, ...] = ()
    description: str = ""

    @property
    def type_name(self) -> str:
        return f"lcmtypes.{self.type.__name__}"

    @property
    def rate_text(self) -> str:
        return "on event" if self.rate_hz is None else f"{self.rate_hz:g} Hz"


@dataclass(frozen=True)
class ActionSpec:
    """An action's name and typed payloads; its five channels derive from the name."""

    name: str
    goal: type
    feedback: type
    result: type
    server: str
    clients: tuple[str, ...] = ()
    description: str = ""

    def channel(self, part: str) -> str:
        return f"actions/{self.name}/{part}"

    def channels(self) -> list[Channel]:
        srv, cli = self.server, self.clients
        what = self.description or self.name
        return [
            Channel(self.channel("goal"), lcmtypes.action_goal_t, "clients", None, (srv,),
                    f"{what}: goals (payload {self.goal.__name__})"),
            Channel(self.channel("cancel"), lcmtypes.goal_id_t, "clients", None, (srv,),
                    f"{what}: cancel by id, by stamp or all"),
            Channel(self.channel("status"), lcmtypes.goal_status_array_t, srv, 10.0, cli,
                    f"{what}: status heartbeat"),
            Channel(self.channel("feedback"), lcmtypes.action_feedback_t, srv, None, cli,
                    f"{what}: feedback (payload {self.feedback.__name__})"),
            Channel(self.channel("result"), lcmtypes.action_result_t, srv, None, cli,
                    f"{what}: results (payload {self.result.__name__})"),
        ]


PING = ActionSpec("ping", lcmtypes.ping_goal_t, lcmtypes.ping_feedback_t, lcmtypes.ping_result_t,
                  server="diagnostics", clients=("rosco ping", "rosco demo"),
                  description="round trip to a live process")

BENCH_NOOP = ActionSpec("bench_noop", lcmtypes.ping_goal_t, lcmtypes.ping_feedback_t,
                        lcmtypes.ping_result_t, server="rosco bench", clients=("rosco bench",),
                        description="no-op action of `rosco bench action-latency`")

ACTIONS: tuple[ActionSpec, ...] = (PING, BENCH_NOOP)

TOPICS: tuple[Channel, ...] = (
    Channel("clock", lcmtypes.sim_clock_t, "sim_bridge", 1000.0, ("every process",),
            "sim time; every process's clock follows it when present"),
    Channel("process_status", lcmtypes.process_status_t, "launcher", 1.0, ("rosco ps",),
            "table of the launched processes"),
    Channel("bench/ping", lcmtypes.ping_goal_t, "rosco bench", None, ("rosco bench",),
            "raw LCM ping of `rosco bench action-latency`"),
    Channel("bench/pong", lcmtypes.ping_goal_t, "rosco bench", None, ("rosco bench",),
            "raw LCM pong (the ping's bytes sent back)"),
)


def all_channels() -> list[Channel]:
    channels = list(TOPICS)
    for action in ACTIONS:
        channels.extend(action.channels())
    return channels


def by_name() -> dict[str, Channel]:
    return {c.name: c for c in all_channels()}


def subscribed_by(process: str) -> list[Channel]:
    return [c for c in all_channels() if process in c.subscribers or "every process" in c.subscribers]


def types_by_fingerprint() -> dict[bytes, type]:
    """Every generated type, keyed by the 8-byte fingerprint that starts its encoding."""
    found: dict[bytes, type] = {}
    for name in dir(lcmtypes):
        cls = getattr(lcmtypes, name)
        if isinstance(cls, type) and hasattr(cls, "_get_packed_fingerprint"):
            found[cls._get_packed_fingerprint()] = cls
    return found
