"""A momentary push button on a wall plate that unlocks a door when pressed.

The pose is on the wall surface at the button's height, +x out of the wall. The cap slides
into its housing on a prismatic joint (positive = pressed in) against a spring: a position
motor holding 0 whose force cap is the force needed to press it. Past `trigger_fraction` of
its travel the button is pressed and unlocks the mechanism named by `unlocks`.
"""
from __future__ import annotations

from typing import Annotated, Any

import pybullet as p
from pydantic import Field, ValidationInfo, field_validator

from rosco.schema import FiniteFloat, StrictModel
from sim_bridge.mechanisms._shapes import (ALONG_X, DARK, METAL, Link, Vec3, articulated,
                                           box_between, cylinder, joint_position, set_limits)
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import Positive

PLATE_M = 0.006
HOUSING_M = 0.012          # the cap sits in a housing this far off the wall
CAP_LENGTH_M = 0.014
CAP_RADIUS_M = 0.015
CAP_MASS_KG = 0.10         # the cap with its plunger
CAP_DAMPING_NSM = 20.0     # a button's travel takes tens of ms, and it stops cleanly at the bottom
JOINT = 0


class PushButtonParams(StrictModel):
    unlocks: str = Field(description="the name of a lockable mechanism (a locked_door) declared before the button")
    travel_m: Positive = Field(0.008, description="how far in m the cap goes in")
    spring_force_n: Positive = Field(4.0, description="the force in N it takes to press the cap in")
    trigger_fraction: Annotated[FiniteFloat, Field(gt=0, le=1)] = Field(
        0.7, description="the part (0..1] of its travel past which the button is pressed")

    @field_validator("unlocks")
    @classmethod
    def _lockable(cls, name: str, info: ValidationInfo) -> str:
        declared = (info.context or {}).get("declared")
        if declared is None or callable(getattr(declared.get(name), "unlock", None)):
            return name
        if name in declared:
            why = f"'{name}' is a {declared[name].kind}, which cannot be unlocked"
        else:
            why = f"no mechanism named '{name}' is declared before the button"
        lockable = [other for other, kind in declared.items() if callable(getattr(kind, "unlock", None))]
        advice = (f"name one of: {', '.join(lockable)}" if lockable else
                  "declare a lockable mechanism (e.g. a locked_door) before the button")
        raise ValueError(f"{why}; {advice}")


@register
class PushButton(Mechanism):
    """A momentary button that unlocks `unlocks`. state: {pressed}."""

    kind = "push_button"
    Params = PushButtonParams
    params: PushButtonParams

    def build(self) -> None:
        self.door = self.ctx.home.mechanisms[self.params.unlocks]
        self.travel_m = self.params.travel_m
        self.spring_force_n = self.params.spring_force_n
        self.trigger_m = self.params.trigger_fraction * self.travel_m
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
