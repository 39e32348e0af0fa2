"""A small free object a gripper can pick up, carry and hand over (a box or a cylinder).

The pose is where its bottom rests (e.g. attached to a table at the table's height). It is
registered in `home.graspable`, which the grippers and the people use to know what may be
held.
"""
from __future__ import annotations

from typing import Any

import pybullet as p

from sim_bridge.mechanisms._shapes import choice, positive
from sim_bridge.world.core import HomeFileError, Mechanism, register

RESTING_GAP_M = 0.001      # spawn just above the support so it settles instead of popping out


@register
class Graspable(Mechanism):
    """params: shape (box | cylinder), width_m, height_m, mass_kg, friction, rgba.
    state: {xyz}."""

    kind = "graspable"

    def build(self) -> None:
        shape = choice(self, "shape", ("box", "cylinder"), "box")
        width = positive(self, "width_m", 0.06)
        height = positive(self, "height_m", 0.12)
        mass = positive(self, "mass_kg", 0.2)
        mu = positive(self, "friction", 1.0)
        rgba = self.params.get("rgba", [0.9, 0.45, 0.1, 1.0])
        if not (isinstance(rgba, list) and len(rgba) == 4
                and all(isinstance(v, (int, float)) and 0 <= v <= 1 for v in rgba)):
            raise HomeFileError(f"{self.ctx.source}: mechanism '{self.name}': field 'params.rgba' "
                                f"must be [r, g, b, a] in 0..1, got {rgba!r}")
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
