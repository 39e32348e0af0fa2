"""A chest of drawers: a static carcass with drawers on prismatic joints, each with its handle.

The pose is the centre of the footprint on the floor, +x out of the front. Drawers slide along
+x against Coulomb friction (a velocity motor holding 0 with a force cap) up to `travel_m`;
they stack from the top down above the plinth, and each has its own handle shape so a
behavior has to cope with a bar, a knob and a lip.
"""
from __future__ import annotations

from typing import Any

import pybullet as p

from sim_bridge.mechanisms._shapes import (ALONG_X, ALONG_Y, LIGHT_WOOD, METAL, WOOD, Link, Part,
                                           Vec3, articulated, box_between, cylinder, dimensions,
                                           friction, joint_position, positive, set_limits)
from sim_bridge.world.core import HomeFileError, Mechanism, register

BOARD_M = 0.018            # carcass board thickness
FRONT_M = 0.020            # drawer front thickness (an overlay front, outside the carcass)
GAP_M = 0.003              # clearance around each drawer front
HANDLES = ("bar", "knob", "lip")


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


@register
class ChestOfDrawers(Mechanism):
    """params: size_m [depth, width, height], plinth_m, travel_m, friction_n, drawer_mass_kg,
    drawers: [{name, handle: bar | knob | lip}, ...] from the top down. state: {drawer: extension_m}."""

    kind = "chest_of_drawers"

    def build(self) -> None:
        depth, width, height = dimensions(self, "size_m", (0.45, 0.8, 1.05))
        plinth = positive(self, "plinth_m", 0.30)
        self.travel_m = positive(self, "travel_m", 0.35)
        self.friction_n = positive(self, "friction_n", 8.0)
        mass = positive(self, "drawer_mass_kg", 2.0)
        drawers = self._drawers()
        slot_h = (height - BOARD_M - plinth) / len(drawers)     # each drawer's share of the front
        tray_d = depth - BOARD_M - 0.02
        if slot_h < 0.08 or self.travel_m > tray_d - 0.03:
            raise HomeFileError(f"{self.ctx.source}: mechanism '{self.name}': {len(drawers)} drawers "
                                f"of travel {self.travel_m} m do not fit a chest of size "
                                f"{[depth, width, height]} with plinth {plinth} m")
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

    def _drawers(self) -> list[tuple[str, str]]:
        entries = self.params.get("drawers", [{"name": "top", "handle": "bar"},
                                              {"name": "bottom", "handle": "knob"}])
        field = f"{self.ctx.source}: mechanism '{self.name}': field 'params.drawers"
        if not isinstance(entries, list) or not entries:
            raise HomeFileError(f"{field}' must be a non-empty list of {{name, handle}}")
        drawers = []
        for i, entry in enumerate(entries):
            if not isinstance(entry, dict) or not entry.get("name"):
                raise HomeFileError(f"{field}[{i}]' must be a mapping with a 'name'")
            handle = entry.get("handle", "bar")
            if handle not in HANDLES:
                raise HomeFileError(f"{field}[{i}].handle' must be one of {', '.join(HANDLES)}, "
                                    f"got {handle!r}")
            drawers.append((str(entry["name"]), handle))
        if len({name for name, _ in drawers}) != len(drawers):
            raise HomeFileError(f"{field}': drawer names must be unique")
        return drawers

    def state(self) -> dict[str, Any]:
        return {name: joint_position(self.ctx.client, self.body, joint)
                for name, joint in self.joints.items()}
