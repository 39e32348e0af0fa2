"""A refrigerator: a hollow cabinet and a hinged door held shut by a magnetic latch.

The pose is the centre of the footprint on the floor, +x out of the front; the hinge is on the
cabinet's -y edge and the handle near the +y edge, so the door swings out toward +x. The latch
is a closing torque that acts only within `latch_angle_rad` of closed, sized so that the
handle needs more than `latch_force_n` (perpendicular to the door) to break it: the thesis'
fridge needs > 40 N, more than one PR2 arm gives. Released near closed the door snaps shut;
released open it stays, held by hinge friction.
"""
from __future__ import annotations

from typing import Any

import pybullet as p
from pydantic import Field

from rosco.schema import StrictModel
from sim_bridge.mechanisms._shapes import (METAL, WHITE, Link, Vec3, articulated, box_between,
                                           cylinder, joint_position, set_limits)
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import Positive, Size3

WALL_M = 0.04              # cabinet wall thickness
DOOR_M = 0.05              # door thickness
HANDLE_STANDOFF_M = 0.05  # room for fingertips behind the bar
HANDLE_INSET_M = 0.06      # handle from the door's free edge
HANDLE_HEIGHT_M = 1.10     # grip point height above the floor
LATCHED_RAD = 0.01         # closer than this, the door is against its seal and the magnet holds
CLOSING_SPEED = 3.0        # rad/s the latch drives toward; its torque cap is what matters
JOINT = 0


class RefrigeratorParams(StrictModel):
    size_m: Size3 = Field([0.65, 0.70, 1.75], description="the cabinet's [depth, width, height] in m")
    door_mass_kg: Positive = Field(8.0, description="the door's mass in kg")
    latch_force_n: Positive = Field(40.0, description="the force in N at the handle, perpendicular to "
                                                      "the door, that breaks the latch")
    latch_angle_rad: Positive = Field(0.087, description="how far in rad from closed the latch pulls")
    hinge_friction_nm: Positive = Field(1.0, description="the hinge's friction torque in N m")
    open_limit_rad: Positive = Field(1.9, description="how far in rad the door opens")


@register
class Refrigerator(Mechanism):
    """A fridge with a latched door. state: {door_angle_rad, latched}."""

    kind = "refrigerator"
    Params = RefrigeratorParams
    params: RefrigeratorParams

    def build(self) -> None:
        depth, width, height = self.params.size_m
        mass = self.params.door_mass_kg
        self.latch_force_n = self.params.latch_force_n
        self.latch_angle_rad = self.params.latch_angle_rad
        self.friction_nm = self.params.hinge_friction_nm
        self.open_limit_rad = self.params.open_limit_rad
        d, w = depth / 2, width / 2
        cabinet = [
            box_between((-d, -w, 0.0), (-d + WALL_M, w, height), WHITE),              # back
            box_between((-d, -w, 0.0), (d, -w + WALL_M, height), WHITE),              # sides
            box_between((-d, w - WALL_M, 0.0), (d, w, height), WHITE),
            box_between((-d, -w, height - WALL_M), (d, w, height), WHITE),            # top
            box_between((-d, -w, 0.0), (d, w, 0.10), WHITE),                          # base
            *(box_between((-d, -w, z - 0.01), (d - 0.05, w, z), WHITE) for z in (0.6, 1.1)),  # shelves
        ]
        grip_y = width - HANDLE_INSET_M
        z0 = 0.02                                       # the door clears the floor
        z_grip = HANDLE_HEIGHT_M - z0
        x_bar = DOOR_M + HANDLE_STANDOFF_M
        door = [box_between((0.0, 0.0, 0.0), (DOOR_M, width, height - z0), WHITE)]
        door += [box_between((DOOR_M, grip_y - 0.008, z - 0.008), (x_bar, grip_y + 0.008, z + 0.008), METAL)
                 for z in (z_grip - 0.17, z_grip + 0.17)]
        door.append(cylinder(0.012, 0.40, (x_bar, grip_y, z_grip)))
        link = Link(door, mass, xyz=(d, -w, z0), joint=p.JOINT_REVOLUTE,
                    axis=(0.0, 0.0, -1.0),             # a positive angle swings the door out
                    com=(DOOR_M / 2, width / 2, (height - z0) / 2))
        c = self.ctx.client
        self.body = articulated(c, self.pose.xyz, self.pose.quat, cabinet, [link])
        self.bodies.append(self.body)
        set_limits(c, self.body, JOINT, 0.0, self.open_limit_rad)
        self.handle_local: Vec3 = (x_bar, grip_y, z_grip)       # grip point, door link frame
        self.pull_local: Vec3 = (1.0, 0.0, 0.0)                  # opening direction there
        self.latch_torque_nm = self.latch_force_n * grip_y        # lever arm: hinge to handle
        self._in_latch = None
        self.update(0.0)

    def update(self, dt: float) -> None:
        in_latch = self.angle() < self.latch_angle_rad
        if in_latch == self._in_latch:
            return
        self._in_latch = in_latch
        # One motor per joint: the magnet's pull near closed, hinge friction elsewhere.
        if in_latch:
            p.setJointMotorControl2(self.body, JOINT, p.VELOCITY_CONTROL, targetVelocity=-CLOSING_SPEED,
                                    force=self.latch_torque_nm, physicsClientId=self.ctx.client)
        else:
            p.setJointMotorControl2(self.body, JOINT, p.VELOCITY_CONTROL, targetVelocity=0.0,
                                    force=self.friction_nm, physicsClientId=self.ctx.client)

    def angle(self) -> float:
        return joint_position(self.ctx.client, self.body, JOINT)

    def state(self) -> dict[str, Any]:
        angle = self.angle()
        return {"door_angle_rad": angle, "latched": angle < LATCHED_RAD}
