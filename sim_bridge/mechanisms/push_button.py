"""A momentary push button on a wall plate that unlocks a door when pressed.

The pose is on the wall surface at the button's height, +x out of the wall. The cap slides
into its housing on a prismatic joint (positive = pressed in) against a spring: a position
motor holding 0 whose force cap is the force needed to press it. Past `trigger_fraction` of
its travel the button is pressed and unlocks the mechanism named by `unlocks`.
"""
from __future__ import annotations

from typing import Any

import pybullet as p

from sim_bridge.mechanisms._shapes import (ALONG_X, DARK, METAL, Link, Vec3, articulated,
                                           box_between, cylinder, joint_position, positive,
                                           set_limits)
from sim_bridge.world.core import HomeFileError, Mechanism, register

PLATE_M = 0.006
HOUSING_M = 0.012          # the cap sits in a housing this far off the wall
CAP_LENGTH_M = 0.014
CAP_RADIUS_M = 0.015
CAP_MASS_KG = 0.10         # the cap with its plunger
CAP_DAMPING_NSM = 20.0     # a button's travel takes tens of ms, and it stops cleanly at the bottom
JOINT = 0


@register
class PushButton(Mechanism):
    """params: unlocks (a mechanism declared before it, with unlock()), travel_m, spring_force_n,
    trigger_fraction. state: {pressed}."""

    kind = "push_button"

    def build(self) -> None:
        target = self.param("unlocks", kind=str)
        door = self.ctx.home.mechanisms.get(target)
        if door is None or not callable(getattr(door, "unlock", None)):
            raise HomeFileError(f"{self.ctx.source}: mechanism '{self.name}': field 'params.unlocks' "
                                f"must name a lockable mechanism declared before it, got {target!r}")
        self.door = door
        self.travel_m = positive(self, "travel_m", 0.008)
        self.spring_force_n = positive(self, "spring_force_n", 4.0)
        fraction = positive(self, "trigger_fraction", 0.7)
        if fraction > 1.0:
            raise HomeFileError(f"{self.ctx.source}: mechanism '{self.name}': field "
                                f"'params.trigger_fraction' must be in (0, 1], got {fraction}")
        self.trigger_m = fraction * self.travel_m
        base = [box_between((0.0, -0.04, -0.06), (PLATE_M, 0.04, 0.06), METAL),
                box_between((PLATE_M, -0.025, -0.025), (HOUSING_M, 0.025, 0.025), DARK)]
        cap = Link([cylinder(CAP_RADIUS_M, CAP_LENGTH_M, (CAP_LENGTH_M / 2, 0.0, 0.0), ALONG_X,
                             rgba=(0.85, 0.1, 0.1, 1.0))],
                   CAP_MASS_KG, xyz=(HOUSING_M, 0.0, 0.0), joint=p.JOINT_PRISMATIC,
                   axis=(-1.0, 0.0, 0.0), com=(CAP_LENGTH_M / 2, 0.0, 0.0))
        c = self.ctx.client
        self.body = articulated(c, self.pose.xyz, self.pose.quat, base, [cap])
        self.bodies.append(self.body)
        p.changeDynamics(self.body, JOINT, jointDamping=CAP_DAMPING_NSM, physicsClientId=c)
        set_limits(c, self.body, JOINT, 0.0, self.travel_m)
        p.setJointMotorControl2(self.body, JOINT, p.POSITION_CONTROL, targetPosition=0.0,
                                force=self.spring_force_n, physicsClientId=c)
        self.press_local: Vec3 = (CAP_LENGTH_M, 0.0, 0.0)       # the cap's face, link frame
        self.press_direction_local: Vec3 = (-1.0, 0.0, 0.0)

    def update(self, dt: float) -> None:
        if self.pressed():
            self.door.unlock()

    def pressed(self) -> bool:
        return joint_position(self.ctx.client, self.body, JOINT) >= self.trigger_m

    def state(self) -> dict[str, Any]:
        return {"pressed": self.pressed()}
