"""A hinged door that stays locked until something (a push button) unlocks it.

The pose is the hinge axis on the floor; the closed leaf runs along +x and the door swings
toward +y, so it is pushed open from the -y side. While locked, the hinge's joint limits are
both 0 (a bolt: no force at the handle moves it); unlocking opens the upper limit and the door
swings with light hinge friction. It stays unlocked.
"""
from __future__ import annotations

from typing import Any

import pybullet as p
from pydantic import Field

from rosco.schema import StrictModel
from sim_bridge.mechanisms._shapes import (ALONG_Y, LIGHT_WOOD, METAL, Link, Vec3, articulated,
                                           box_between, cylinder, friction, joint_position, set_limits)
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import Positive, Size2

THICKNESS_M = 0.04
FLOOR_GAP_M = 0.01
HANDLE_HEIGHT_M = 1.0
HANDLE_INSET_M = 0.10      # handle grip point from the free edge
HANDLE_STANDOFF_M = 0.05
JOINT = 0


class LockedDoorParams(StrictModel):
    size_m: Size2 = Field([0.86, 2.0], description="the door leaf's [width, height] in m")
    mass_kg: Positive = Field(15.0, description="the leaf's mass in kg")
    hinge_friction_nm: Positive = Field(1.0, description="the hinge's friction torque in N m")
    open_limit_rad: Positive = Field(1.7, description="how far in rad the door opens once unlocked")


@register
class LockedDoor(Mechanism):
    """A door a button unlocks. state: {angle_rad, locked}."""

    kind = "locked_door"
    Params = LockedDoorParams
    params: LockedDoorParams

    def build(self) -> None:
        width, height = self.params.size_m
        mass = self.params.mass_kg
        self.friction_nm = self.params.hinge_friction_nm
        self.open_limit_rad = self.params.open_limit_rad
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
