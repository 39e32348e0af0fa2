"""A small free object a gripper can pick up, carry and hand over (a box or a cylinder).

The pose is where its bottom rests (e.g. attached to a table at the table's height). It is
registered in `home.graspable`, which the grippers and the people use to know what may be
held.
"""
from __future__ import annotations

from typing import Any, Literal

import pybullet as p
from pydantic import Field

from rosco.schema import StrictModel
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import RGBA, Positive

RESTING_GAP_M = 0.001      # spawn just above the support so it settles instead of popping out


class GraspableParams(StrictModel):
    shape: Literal["box", "cylinder"] = Field("box", description="box or cylinder")
    width_m: Positive = Field(0.06, description="its width (a box's side, a cylinder's diameter) in m")
    height_m: Positive = Field(0.12, description="its height in m")
    mass_kg: Positive = Field(0.2, description="its mass in kg")
    friction: Positive = Field(1.0, description="its lateral friction coefficient")
    rgba: RGBA = Field([0.9, 0.45, 0.1, 1.0], description="its colour [r, g, b, a], each 0..1")


@register
class Graspable(Mechanism):
    """A box or a cylinder standing on its base. state: {xyz}."""

    kind = "graspable"
    Params = GraspableParams
    params: GraspableParams

    def build(self) -> None:
        shape = self.params.shape
        width = self.params.width_m
        height = self.params.height_m
        mass = self.params.mass_kg
        mu = self.params.friction
        rgba = self.params.rgba
        c = self.ctx.client
        if shape == "box":
            half = [width / 2, width / 2, height / 2]
            collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba,
                                         physicsClientId=c)
        else:
            collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=width / 2, height=height,
                                               physicsClientId=c)
            visual = p.createVisualShape(p.GEOM_CYLINDER, radius=width / 2, length=height,
                                         rgbaColor=rgba, physicsClientId=c)
        xyz, _ = p.multiplyTransforms(self.pose.xyz, self.pose.quat,
                                      (0.0, 0.0, height / 2 + RESTING_GAP_M), (0, 0, 0, 1))
        self.body = p.createMultiBody(mass, collision, visual, xyz, self.pose.quat, physicsClientId=c)
        p.changeDynamics(self.body, -1, lateralFriction=mu, physicsClientId=c)
        self.bodies.append(self.body)
        self.ctx.home.graspable[self.body] = self.name

    def state(self) -> dict[str, Any]:
        xyz, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=self.ctx.client)
        return {"xyz": list(xyz)}
