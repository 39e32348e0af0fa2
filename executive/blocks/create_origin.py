"""create_origin: a frame at a position, oriented like its parent; or at a point a person clicks."""
from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from executive.blocks import Block, BlockContext, register
from executive.params import Param
from rosco.clicks import wait_for_click
from rosco.frames import FrameError, Transform


@register
class CreateOrigin(Block):
    name = "create_origin"
    doc = ("Makes a frame named after this node at a position in a parent frame (same orientation as the "
           "parent); with wait_for_point, at the next point a person clicks (`rosco click X Y Z --frame F`).")
    makes_frame = True
    outcomes = ("timed_out",)
    params = (Param("parent", "frame", "the frame the position is in, and whose orientation it takes",
                    "base_footprint"),
              Param("x", "float", "position x", 0.0, unit="m", minimum=-50.0, maximum=50.0),
              Param("y", "float", "position y", 0.0, unit="m", minimum=-50.0, maximum=50.0),
              Param("z", "float", "position z", 0.0, unit="m", minimum=-5.0, maximum=5.0),
              Param("wait_for_point", "bool", "wait for a clicked point instead of x, y, z", False),
              Param("timeout", "float", "how long to wait for the click", 120.0, unit="s", minimum=0.0,
                    maximum=3600.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        services, parent = ctx.services, params["parent"]
        position = np.array([params["x"], params["y"], params["z"]])
        if params["wait_for_point"]:
            click = wait_for_click(services.bus, services.clock, params["timeout"], ctx.cancelled)
            if ctx.cancelled.is_set():
                return "preempted"
            if click is None:
                ctx.reason.append(f"no point was clicked within {params['timeout']:g} s")
                return "timed_out"
            try:
                in_parent = services.frames.lookup(parent, click.frame, click.stamp)
            except FrameError:
                try:
                    in_parent = services.frames.lookup(parent, click.frame)
                except FrameError as err:
                    return ctx.abort(f"the clicked point's frame: {err}")
            position = in_parent.apply(click.xyz)
        services.set_frame(ctx.name, parent, Transform(position, Rotation.identity()))
        return "succeeded"
