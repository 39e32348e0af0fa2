"""tag_frame: a task frame defined relative to a fiducial tag, kept when the tag is out of view."""
from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from executive.blocks import Block, BlockContext, register
from executive.params import Param
from rosco.actions.client import ActionServerUnavailable
from rosco.frames import Transform


@register
class TagFrame(Block):
    name = "tag_frame"
    doc = ("Makes a frame named after this node at an offset from ArUco tag <tag_id>: looks for the tag "
           "(up to `timeout` if it was never seen; its last known pose is used when it is out of view now).")
    makes_frame = True
    outcomes = ("timed_out",)
    params = (Param("tag_id", "int", "the tag's id", minimum=0, maximum=49),
              Param("x", "float", "offset along the tag's x", 0.0, unit="m", minimum=-3.0, maximum=3.0),
              Param("y", "float", "offset along the tag's y", 0.0, unit="m", minimum=-3.0, maximum=3.0),
              Param("z", "float", "offset along the tag's z (out of the surface)", 0.0, unit="m",
                    minimum=-3.0, maximum=3.0),
              Param("roll", "float", "rotation about x", 0.0, unit="deg", minimum=-180.0, maximum=180.0),
              Param("pitch", "float", "rotation about y", 0.0, unit="deg", minimum=-180.0, maximum=180.0),
              Param("yaw", "float", "rotation about z", 0.0, unit="deg", minimum=-180.0, maximum=180.0),
              Param("timeout", "float", "how long to look for a tag never seen before", 10.0, unit="s",
                    minimum=0.0, maximum=600.0))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        tag = f"tag_{params['tag_id']}"
        try:
            known = ctx.services.look_for_tag(params["tag_id"], params["timeout"], ctx.cancelled)
        except ActionServerUnavailable as err:
            return ctx.abort(str(err))
        if ctx.cancelled.is_set():
            return "preempted"
        if not known:
            ctx.reason.append(f"{tag} was not seen within {params['timeout']:g} s: look at the tag first")
            return "timed_out"
        offset = Transform(np.array([params["x"], params["y"], params["z"]]),
                           Rotation.from_euler("xyz", [params["roll"], params["pitch"], params["yaw"]]))
        ctx.services.set_frame(ctx.name, tag, offset)
        return "succeeded"
