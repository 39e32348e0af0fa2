"""A rocker switch: a plate on a horizontal hinge through its middle, in a wall bezel.

Pressing the top half in turns it on, the bottom half off; a detent holds either end. The pose
is on the wall surface at the switch's height, +x out of the wall into the room.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import pybullet as p
from pydantic import Field

from sim_bridge.mechanisms._shapes import (DARK, WHITE, BistableSwitch, Link, SwitchParams, articulated,
                                           box, box_between)
from sim_bridge.world.core import register

PLATE_THICKNESS_M = 0.006
ROCKER_THICKNESS_M = 0.010
ROCKER_MASS_KG = 0.015
PRESS_FRACTION = 0.7       # press points sit at 70 % of the half-height from the hinge


@dataclass(frozen=True)
class RockerStyle:
    width_m: float
    height_m: float
    throw_rad: float
    plate_m: tuple[float, float]
    rgba: tuple[float, float, float, float]


STYLES = {
    "decora": RockerStyle(0.033, 0.066, 0.12, (0.070, 0.115), WHITE),
    "mini": RockerStyle(0.020, 0.034, 0.20, (0.050, 0.080), DARK),
}


class RockerSwitchParams(SwitchParams):
    style: Literal["decora", "mini"] = Field("decora", description="the rocker's style")


@register
class RockerSwitch(BistableSwitch):
    """A rocker of one of STYLES."""

    kind = "rocker_switch"
    Params = RockerSwitchParams
    params: RockerSwitchParams

    def _make_body(self) -> None:
        self.style = self.params.style
        s = STYLES[self.style]
        plate_w, plate_h = s.plate_m
        # The pivot stands off the wall far enough that the pressed-in edge never reaches it.
        pivot_x = PLATE_THICKNESS_M + ROCKER_THICKNESS_M / 2 + s.height_m / 2 * s.throw_rad
        base = [box_between((0.0, -plate_w / 2, -plate_h / 2),
                            (PLATE_THICKNESS_M, plate_w / 2, plate_h / 2))]
        rocker = Link(parts=[box((ROCKER_THICKNESS_M / 2, s.width_m / 2, s.height_m / 2),
                                 (0.0, 0.0, 0.0), s.rgba)],
                      mass=ROCKER_MASS_KG, xyz=(pivot_x, 0.0, 0.0), joint=p.JOINT_REVOLUTE,
                      axis=(0.0, -1.0, 0.0))     # a positive angle presses the top half in
        self.body = articulated(self.ctx.client, self.pose.xyz, self.pose.quat, base, [rocker])
        self.throw_rad = s.throw_rad
        arm = PRESS_FRACTION * s.height_m / 2
        face = ROCKER_THICKNESS_M / 2
        self.press_local = {"on": ((face, 0.0, arm), (-1.0, 0.0, 0.0)),
                            "off": ((face, 0.0, -arm), (-1.0, 0.0, 0.0))}
        self.press_arm_m = arm
