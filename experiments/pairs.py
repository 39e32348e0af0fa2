"""The behavior pairs the learning experiment trains (thesis tables 9 to 12), and how the
simulator's ground truth says whether each action's effect happened.

A pair is two actions on one device, each the other's complement: switch off and on, pull and
push. Each action names its behavior (a shipped file with a `learning` node of that action) and
its deployment (a drawer's push acts on the open drawer's deployment).

Hand-made pairs (tables 9 and 10) are the shipped learning behaviors. User-style pairs (tables 11
and 12, behaviors/learning/users/) act on the same devices the way the thesis' participants
built theirs: another side of the hand, another opening, orientation or offset, each pair named
after how it touches the device.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

OPEN_M = 0.10       # a drawer this far out was pulled open (the pull behaviors leave it ~29 cm out)
CLOSED_M = 0.05     # and this far in, pushed closed


@dataclass(frozen=True)
class Effect:
    """What ground truth must show after the action: a room's light on/off, or a drawer out/in."""

    kind: str                   # "light" or "drawer"
    where: str                  # the room (its ceiling light) or "room/lamp"; or "mechanism/drawer"
    present: bool               # light on / drawer open

    def holds(self, lights: dict[str, bool], mechanisms: dict[str, dict[str, Any]]) -> bool:
        if self.kind == "light":
            return bool(lights[self.where]) == self.present
        mechanism, drawer = self.where.split("/")
        out = float(mechanisms[mechanism][drawer])
        return out > OPEN_M if self.present else out < CLOSED_M

    def describe(self) -> str:
        if self.kind == "light":
            room, _, lamp = self.where.partition("/")
            light = f"{lamp.replace('_', ' ')} of the {room.replace('_', ' ')}" if lamp else \
                f"{room.replace('_', ' ')} light"
            return f"the {light} {'on' if self.present else 'off'}"
        mechanism, drawer = self.where.split("/")
        return (f"the {drawer} drawer of {mechanism} more than {OPEN_M * 100:g} cm out" if self.present else
                f"the {drawer} drawer of {mechanism} less than {CLOSED_M * 100:g} cm out")


@dataclass(frozen=True)
class Act:
    action: str
    deployment: str
    effect: Effect
    label: str                  # its row in the tables, as the thesis names them
    folder: str = "behaviors/learning"

    @property
    def behavior(self) -> str:
        return f"{self.folder}/{self.action}.yaml"


@dataclass(frozen=True)
class Pair:
    name: str
    device: str                 # what it is, for the report
    first: Act
    second: Act
    authored: str = "hand"      # "hand" (tables 9, 10) or "user" (tables 11, 12)

    @property
    def acts(self) -> tuple[Act, Act]:
        return self.first, self.second

    def complement(self, act: Act) -> Act:
        return self.second if act is self.first else self.first


def _lights(name: str, room: str, deployment: str, device: str) -> Pair:
    return Pair(name, device,
                Act(f"{name}_off", deployment, Effect("light", room, False), f"{device} off"),
                Act(f"{name}_on", deployment, Effect("light", room, True), f"{device} on"))


def _rocker(name: str, lamp: str, device: str) -> Pair:
    """The lamp is off at the start: on first."""
    return Pair(name, device,
                Act(f"{name}_on", name, Effect("light", lamp, True), f"{device} on"),
                Act(f"{name}_off", name, Effect("light", lamp, False), f"{device} off"))


def _drawer(name: str, drawer: str, deployment: str, device: str) -> Pair:
    where = f"bedroom_drawers/{drawer}"
    return Pair(name, device,
                Act(f"{name}_pull", deployment, Effect("drawer", where, True), f"{device} open"),
                Act(f"{name}_push", f"{deployment}_open", Effect("drawer", where, False), f"{device} close"))


USERS = "behaviors/learning/users"


def _user_lights(name: str, room: str, deployment: str, device: str) -> Pair:
    return Pair(name, device,
                Act(f"{name}_off", deployment, Effect("light", room, False), f"{device} off", USERS),
                Act(f"{name}_on", deployment, Effect("light", room, True), f"{device} on", USERS), "user")


def _user_rocker(name: str, deployment: str, lamp: str, device: str) -> Pair:
    return Pair(name, device,
                Act(f"{name}_on", deployment, Effect("light", lamp, True), f"{device} on", USERS),
                Act(f"{name}_off", deployment, Effect("light", lamp, False), f"{device} off", USERS), "user")


PAIRS: dict[str, Pair] = {pair.name: pair for pair in (
    _lights("living_light", "living_room", "living_light", "Living room switch"),
    _lights("kitchen_light", "kitchen", "kitchen_light", "Kitchen switch"),
    _lights("bedroom_light", "bedroom", "bedroom_light", "Bedroom switch"),
    _drawer("bedroom_drawers", "top", "bedroom_drawers", "Top drawer (bar handle)"),
    _drawer("bedroom_drawers_middle", "middle", "bedroom_drawers_middle", "Middle drawer (knob)"),
    _rocker("living_rocker", "living_room/floor_lamp", "Living room rocker (decora)"),
    _rocker("closet_rocker", "kitchen/counter_lamp", "Kitchen rocker (mini)"),
    _user_lights("living_light_side", "living_room", "living_light", "Switch (1), side of the hand"),
    _user_lights("living_light_angled", "living_room", "living_light", "Switch (2), half-open hand at an angle"),
    _user_rocker("living_rocker_flat", "living_rocker", "living_room/floor_lamp", "Rocker (1), rolled closed hand"),
    _user_rocker("living_rocker_tips", "living_rocker", "living_room/floor_lamp", "Rocker (2), two fingertips"),
)}
