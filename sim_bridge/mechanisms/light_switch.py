"""A wall light switch: a bistable lever on a wall plate that switches a room's light (up = on).

The pose is on the wall surface at the switch's height, +x out of the wall into the room.
Styles differ in what a gripper has to hit: the thesis' `toggle` is a 0.8 cm wide lever
(fingertips are 2 cm), `big_toggle` a thicker, longer one, `paddle` a wide flat lever.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import pybullet as p
from pydantic import Field

from sim_bridge.mechanisms._shapes import (ALONG_X, DARK, WHITE, BistableSwitch, Link, SwitchParams,
                                           articulated, box, box_between, cylinder)
from sim_bridge.world.core import register

PLATE_THICKNESS_M = 0.006
HINGE_X_M = 0.012          # the lever pivots inside the bushing, in front of the plate
LEVER_MASS_KG = 0.01
BUSHING_RADIUS_M = 0.007


@dataclass(frozen=True)
class LeverStyle:
    width_m: float         # across the lever (along the wall)
    thickness_m: float
    length_m: float        # from the hinge to the tip
    throw_deg: float       # each end stop, from the centre
    plate_m: tuple[float, float]   # plate width, height
    rgba: tuple[float, float, float, float]


STYLES = {
    "toggle": LeverStyle(0.008, 0.008, 0.022, 20.0, (0.070, 0.115), WHITE),
    "big_toggle": LeverStyle(0.014, 0.012, 0.036, 22.0, (0.080, 0.125), DARK),
    "paddle": LeverStyle(0.040, 0.006, 0.028, 16.0, (0.080, 0.125), WHITE),
}


class LightSwitchParams(SwitchParams):
    style: Literal["toggle", "big_toggle", "paddle"] = Field("toggle", description="the lever's style")


@register
class LightSwitch(BistableSwitch):
    """A lever of one of STYLES."""

    kind = "light_switch"
    Params = LightSwitchParams
    params: LightSwitchParams

    def _make_body(self) -> None:
        self.style = self.params.style
        s = STYLES[self.style]
        plate_w, plate_h = s.plate_m
        base = [
            box_between((0.0, -plate_w / 2, -plate_h / 2),
                        (PLATE_THICKNESS_M, plate_w / 2, plate_h / 2)),
            cylinder(BUSHING_RADIUS_M, 2 * (HINGE_X_M - PLATE_THICKNESS_M),
                     (PLATE_THICKNESS_M, 0.0, 0.0), ALONG_X, rgba=WHITE),
        ]
        lever = Link(parts=[box((s.length_m / 2, s.width_m / 2, s.thickness_m / 2),
                                (s.length_m / 2, 0.0, 0.0), s.rgba)],
                     mass=LEVER_MASS_KG, xyz=(HINGE_X_M, 0.0, 0.0), joint=p.JOINT_REVOLUTE,
                     axis=(0.0, -1.0, 0.0),      # a positive angle lifts the tip
                     com=(s.length_m / 2, 0.0, 0.0))
        self.body = articulated(self.ctx.client, self.pose.xyz, self.pose.quat, base, [lever])
        self.throw_rad = math.radians(s.throw_deg)
        tip = (0.9 * s.length_m, 0.0, 0.0)
        self.press_local = {"on": (tip, (0.0, 0.0, 1.0)), "off": (tip, (0.0, 0.0, -1.0))}
        self.press_arm_m = tip[0]
