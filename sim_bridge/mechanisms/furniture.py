"""Static furniture: a table to put things on and an open trash can to drop things into.

Poses are the centre of the footprint on the floor, +x toward the room. Their state says which
graspable objects are on or in them, so an evaluation can tell "put on the table" from "thrown
away" without asking a behavior.
"""
from __future__ import annotations

import math
from abc import abstractmethod
from typing import Any

import pybullet as p
from pydantic import Field

from rosco.schema import StrictModel
from sim_bridge.mechanisms._shapes import DARK, WOOD, Part, articulated, box, box_between, cylinder
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import Positive, Size3

TOP_M = 0.03               # table top thickness
LEG_M = 0.05               # square legs
BIN_WALL_M = 0.01
BIN_STAVES = 12            # the bin's round wall, as flat staves (so it stays open at the top)


class _Furniture(Mechanism):
    """A static body; `_holds(x, y, z)` (local frame) says whether an object there is held by it."""

    def _place(self, parts: list[Part]) -> None:
        self.body = articulated(self.ctx.client, self.pose.xyz, self.pose.quat, parts)
        self.bodies.append(self.body)

    @abstractmethod
    def _holds(self, x: float, y: float, z: float) -> bool: ...

    def _held_objects(self) -> list[str]:
        c = self.ctx.client
        inverse = p.invertTransform(self.pose.xyz, self.pose.quat)
        names = []
        for body, name in self.ctx.home.graspable.items():
            xyz, _ = p.getBasePositionAndOrientation(body, physicsClientId=c)
            local, _ = p.multiplyTransforms(inverse[0], inverse[1], xyz, (0, 0, 0, 1))
            if self._holds(*local):
                names.append(name)
        return sorted(names)


class TableParams(StrictModel):
    size_m: Size3 = Field([0.6, 1.0, 0.74], description="the table's [depth, width, height] in m")


@register
class Table(_Furniture):
    """A four-legged table. state: {on_top: [graspable names]}."""

    kind = "table"
    Params = TableParams
    params: TableParams

    def build(self) -> None:
        depth, width, height = self.params.size_m
        self.size = (depth, width, height)
        d, w = depth / 2, width / 2
        parts = [box_between((-d, -w, height - TOP_M), (d, w, height), WOOD)]
        inset = LEG_M / 2 + 0.03
        parts += [box((LEG_M / 2, LEG_M / 2, (height - TOP_M) / 2),
                      (sx * (d - inset), sy * (w - inset), (height - TOP_M) / 2), WOOD)
                  for sx in (-1, 1) for sy in (-1, 1)]
        self._place(parts)

    def _holds(self, x: float, y: float, z: float) -> bool:
        depth, width, height = self.size
        return abs(x) <= depth / 2 and abs(y) <= width / 2 and height <= z <= height + 0.3

    def state(self) -> dict[str, Any]:
        return {"on_top": self._held_objects()}


class TrashCanParams(StrictModel):
    radius_m: Positive = Field(0.16, description="the can's radius in m")
    height_m: Positive = Field(0.40, description="the can's height in m")


@register
class TrashCan(_Furniture):
    """An open round bin. state: {contents: [graspable names]}."""

    kind = "trash_can"
    Params = TrashCanParams
    params: TrashCanParams

    def build(self) -> None:
        self.radius_m = self.params.radius_m
        self.height_m = self.params.height_m
        r, h = self.radius_m, self.height_m
        stave_half_w = math.pi * r / BIN_STAVES * 1.05
        parts = [cylinder(r, BIN_WALL_M, (0.0, 0.0, BIN_WALL_M / 2), rgba=DARK)]
        for i in range(BIN_STAVES):
            a = 2 * math.pi * i / BIN_STAVES
            parts.append(Part(p.GEOM_BOX, xyz=((r - BIN_WALL_M / 2) * math.cos(a),
                                               (r - BIN_WALL_M / 2) * math.sin(a), h / 2),
                              half=(BIN_WALL_M / 2, stave_half_w, h / 2),
                              quat=tuple(p.getQuaternionFromEuler([0.0, 0.0, a])), rgba=DARK))
        self._place(parts)

    def _holds(self, x: float, y: float, z: float) -> bool:
        return math.hypot(x, y) < self.radius_m and z < self.height_m

    def state(self) -> dict[str, Any]:
        return {"contents": self._held_objects()}
