"""A hinged door that stays locked until something (a push button) unlocks it.

The pose is the hinge axis on the floor; the closed leaf runs along +x and the door swings
toward +y, so it is pushed open from the -y side. While locked, the hinge's joint limits are
both 0 (a bolt: no force at the handle moves it); unlocking opens the upper limit and the door
swings with light hinge friction. It stays unlocked.
"""
from __future__ import annotations

from typing import Any

import pybullet as p

from sim_bridge.mechanisms._shapes import (ALONG_Y, LIGHT_WOOD, METAL, Link, Vec3, articulated,
                                           box_between, cylinder, dimensions, friction,
                                           joint_position, positive, set_limits)
from sim_bridge.world.core import Mechanism, register

THICKNESS_M = 0.04
FLOOR_GAP_M = 0.01
HANDLE_HEIGHT_M = 1.0
HANDLE_INSET_M = 0.10      # handle grip point from the free edge
HANDLE_STANDOFF_M = 0.05
JOINT = 0


@register
class LockedDoor(Mechanism):
    """params: size_m [width, height], mass_kg, hinge_friction_nm, open_limit_rad.
    state: {angle_rad, locked}."""

    kind = "locked_door"

    def build(self) -> None:
        width, height = dimensions(self, "size_m", (0.86, 2.0))
        mass = positive(self, "mass_kg", 15.0)
        self.friction_nm = positive(self, "hinge_friction_nm", 1.0)
        self.open_limit_rad = positive(self, "open_limit_rad", 1.7)
        t = THICKNESS_M / 2
        z = HANDLE_HEIGHT_M - FLOOR_GAP_M
        x_grip = width - HANDLE_INSET_M
        leaf = [box_between((0.0, -t, 0.0), (width, t, height), LIGHT_WOOD)]
        for side in (-1.0, 1.0):       # a lever handle on each face: rose, neck, lever
            x_rose = x_grip + 0.04
            y_lever = side * (t + HANDLE_STANDOFF_M)
            leaf += [cylinder(0.025, 0.01, (x_rose, side * (t + 0.005), z), ALONG_Y),
                     cylinder(0.008, HANDLE_STANDOFF_M, (x_rose, side * (t + HANDLE_STANDOFF_M / 2), z),
                              ALONG_Y),
                     box_between((x_grip - 0.06, y_lever - 0.01, z - 0.01),
                                 (x_grip + 0.05, y_lever + 0.01, z + 0.01), METAL)]
        post = [cylinder(0.015, height, (0.0, 0.0, FLOOR_GAP_M + height / 2), rgba=METAL)]
        link = Link(leaf, mass, xyz=(0.0, 0.0, FLOOR_GAP_M), joint=p.JOINT_REVOLUTE,
                    axis=(0.0, 0.0, 1.0), com=(width / 2, 0.0, height / 2))
        c = self.ctx.client
        self.body = articulated(c, self.pose.xyz, self.pose.quat, post, [link])
        self.bodies.append(self.body)
        friction(c, self.body, JOINT, self.friction_nm)
        self.handle_local: Vec3 = (x_grip, -(t + HANDLE_STANDOFF_M), z)   # the -y (push) side
        self.push_local: Vec3 = (0.0, 1.0, 0.0)
        self.locked = True
        set_limits(c, self.body, JOINT, 0.0, 0.0)

    def unlock(self) -> None:
        """Release the bolt (called by the push button)."""
        if self.locked:
            self.locked = False
            set_limits(self.ctx.client, self.body, JOINT, 0.0, self.open_limit_rad)

    def angle(self) -> float:
        return joint_position(self.ctx.client, self.body, JOINT)

    def state(self) -> dict[str, Any]:
        return {"angle_rad": self.angle(), "locked": self.locked}
