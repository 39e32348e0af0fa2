"""A chest of drawers: a static carcass with drawers on prismatic joints, each with its handle.

The pose is the centre of the footprint on the floor, +x out of the front. Drawers slide along
+x against Coulomb friction (a velocity motor holding 0 with a force cap) up to `travel_m`;
they stack from the top down above the plinth, and each has its own handle shape so a
behavior has to cope with a bar, a knob and a lip.
"""
from __future__ import annotations

from typing import Any, Literal

import pybullet as p
from pydantic import Field, model_validator

from rosco.schema import FieldError, StrictModel
from sim_bridge.mechanisms._shapes import (ALONG_X, ALONG_Y, LIGHT_WOOD, METAL, WOOD, Link, Part,
                                           Vec3, articulated, box_between, cylinder, friction,
                                           joint_position, set_limits)
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import Positive, Size3

BOARD_M = 0.018            # carcass board thickness
FRONT_M = 0.020            # drawer front thickness (an overlay front, outside the carcass)
GAP_M = 0.003              # clearance around each drawer front
MIN_SLOT_M = 0.08          # the least height of a drawer's share of the front
TRAY_MARGIN_M = 0.03       # a drawer at its stop keeps this much of its tray inside


def _handle(style: str, slot_h: float) -> tuple[list[Part], Vec3]:
    """A handle's parts on a drawer front (link frame: front face at x = FRONT_M), and its grip point."""
    x0 = FRONT_M
    if style == "bar":        # a bar pull on two standoffs
        parts = [box_between((x0, y - 0.005, -0.005), (x0 + 0.045, y + 0.005, 0.005), METAL)
                 for y in (-0.07, 0.07)]
        parts.append(cylinder(0.007, 0.18, (x0 + 0.045, 0.0, 0.0), ALONG_Y))   # 38 mm behind it
        return parts, (x0 + 0.045, 0.0, 0.0)
    if style == "knob":       # a mushroom knob on a stem
        return ([cylinder(0.008, 0.03, (x0 + 0.015, 0.0, 0.0), ALONG_X),
                 cylinder(0.02, 0.012, (x0 + 0.036, 0.0, 0.0), ALONG_X)],
                (x0 + 0.036, 0.0, 0.0))
    # a lip: a ledge along the top edge of the front that fingers hook under
    top = slot_h / 2 - GAP_M
    return ([box_between((x0, -0.15, top - 0.012), (x0 + 0.028, 0.15, top), METAL)],
            (x0 + 0.02, 0.0, top - 0.02))


def _drawer(slot_h: float, tray_d: float, half_w: float) -> list[Part]:
    """A drawer's front and open tray (link frame: the front's back face at x = 0)."""
    y = half_w - BOARD_M - 0.004               # tray half-width inside the carcass sides
    h = slot_h / 2 - BOARD_M / 2 - 0.01        # tray half-height inside the slot
    t = 0.012                                  # tray board thickness
    return [
        box_between((0.0, -half_w + GAP_M, -slot_h / 2 + GAP_M),                # front
                    (FRONT_M, half_w - GAP_M, slot_h / 2 - GAP_M), LIGHT_WOOD),
        box_between((-tray_d, -y, -h), (0.0, y, -h + t), LIGHT_WOOD),           # bottom
        box_between((-tray_d, -y, -h), (0.0, -y + t, h), LIGHT_WOOD),           # sides
        box_between((-tray_d, y - t, -h), (0.0, y, h), LIGHT_WOOD),
        box_between((-tray_d, -y, -h), (-tray_d + t, y, h), LIGHT_WOOD),        # back
    ]


class Drawer(StrictModel):
    name: str = Field(min_length=1, description="the drawer's name (its key in the chest's state)")
    handle: Literal["bar", "knob", "lip"] = Field("bar", description="its handle: bar, knob or lip")


class ChestOfDrawersParams(StrictModel):
    size_m: Size3 = Field([0.45, 0.8, 1.05], description="the chest's [depth, width, height] in m")
    plinth_m: Positive = Field(0.30, description="the height in m of the plinth under the lowest drawer")
    travel_m: Positive = Field(0.35, description="how far in m each drawer slides out to its stop")
    friction_n: Positive = Field(8.0, description="each drawer's sliding friction in N")
    drawer_mass_kg: Positive = Field(2.0, description="each drawer's mass in kg")
    drawers: list[Drawer] = Field([Drawer(name="top", handle="bar"), Drawer(name="bottom", handle="knob")],
                                  min_length=1, description="the drawers from the top down, a list of {name, handle}")

    @model_validator(mode="after")
    def _fits(self) -> "ChestOfDrawersParams":
        names = [drawer.name for drawer in self.drawers]
        for index, name in enumerate(names):
            if name in names[:index]:
                raise FieldError(f"a second drawer named '{name}'; give each drawer its own name",
                                 "drawers", index, "name")
        depth, height = self.size_m[0], self.size_m[2]
        if self.slot_m < MIN_SLOT_M:
            raise FieldError(f"{len(self.drawers)} drawers leave each {self.slot_m:.3f} m of the front "
                             f"(under {MIN_SLOT_M} m) on a chest {height} m high with a {self.plinth_m} m "
                             f"plinth; use fewer drawers, a taller chest or a lower plinth", "drawers")
        if self.travel_m > self.tray_m - TRAY_MARGIN_M:
            raise FieldError(f"a drawer {self.tray_m:.3f} m deep (a chest {depth} m deep) cannot slide out "
                             f"{self.travel_m} m; give at most {self.tray_m - TRAY_MARGIN_M:.3f}", "travel_m")
        return self

    @property
    def slot_m(self) -> float:
        """Each drawer's share of the front's height."""
        return (self.size_m[2] - BOARD_M - self.plinth_m) / len(self.drawers)

    @property
    def tray_m(self) -> float:
        """The depth of a drawer's tray."""
        return self.size_m[0] - BOARD_M - 0.02


@register
class ChestOfDrawers(Mechanism):
    """Drawers stacked from the top down, each with its handle. state: {drawer: extension_m}."""

    kind = "chest_of_drawers"
    Params = ChestOfDrawersParams
    params: ChestOfDrawersParams

    def build(self) -> None:
        depth, width, height = self.params.size_m
        plinth = self.params.plinth_m
        self.travel_m = self.params.travel_m
        self.friction_n = self.params.friction_n
        mass = self.params.drawer_mass_kg
        drawers = [(drawer.name, drawer.handle) for drawer in self.params.drawers]
        slot_h = self.params.slot_m
        tray_d = self.params.tray_m
        d, w = depth / 2, width / 2
        carcass = [
            box_between((-d, -w, 0.0), (-d + BOARD_M, w, height), WOOD),           # back
            box_between((-d, -w, 0.0), (d, -w + BOARD_M, height), WOOD),           # sides
            box_between((-d, w - BOARD_M, 0.0), (d, w, height), WOOD),
            box_between((-d, -w, height - BOARD_M), (d, w, height), WOOD),         # top
            box_between((d - BOARD_M, -w, 0.0), (d, w, plinth), WOOD),             # plinth
            box_between((-d, -w, plinth - BOARD_M), (d, w, plinth), WOOD),         # bottom
        ]
        links = []
        self.handles: dict[str, Vec3] = {}       # grip point of each drawer, in its link frame
        self.joints: dict[str, int] = {}
        for i, (name, style) in enumerate(drawers):
            z_top = height - BOARD_M - i * slot_h
            if i < len(drawers) - 1:             # a divider between this slot and the next
                z_div = z_top - slot_h
                carcass.append(box_between((-d, -w, z_div - BOARD_M / 2),
                                           (d, w, z_div + BOARD_M / 2), WOOD))
            handle_parts, grip = _handle(style, slot_h)
            links.append(Link(_drawer(slot_h, tray_d, w) + handle_parts, mass,
                              xyz=(d, 0.0, z_top - slot_h / 2), joint=p.JOINT_PRISMATIC,
                              axis=(1.0, 0.0, 0.0), com=(-tray_d / 2, 0.0, 0.0)))
            self.handles[name] = grip
            self.joints[name] = i
        c = self.ctx.client
        self.body = articulated(c, self.pose.xyz, self.pose.quat, carcass, links)
        self.bodies.append(self.body)
        for joint in self.joints.values():
            set_limits(c, self.body, joint, 0.0, self.travel_m)
            friction(c, self.body, joint, self.friction_n)

    def state(self) -> dict[str, Any]:
        return {name: joint_position(self.ctx.client, self.body, joint)
                for name, joint in self.joints.items()}
