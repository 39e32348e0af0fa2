"""A printed ArUco marker stuck on a surface, so the robot can find mechanisms by their tags.

The marker frame follows OpenCV's ArUco convention: origin at the marker's centre, x to the
marker image's right, y to its top, z out of the printed face. So the pose that solvePnP
(SOLVEPNP_IPPE_SQUARE) returns for a detection is the pose this mechanism reports.
An upright tag on a wall facing yaw ψ (degrees) has rpy_deg [90, 0, ψ + 90]; place it ~2 mm
in front of the surface it is stuck on, or the surface hides it.
"""
from __future__ import annotations

import difflib
from typing import Any

import cv2
import numpy as np
from pydantic import Field, field_validator, model_validator

from rosco.schema import FieldError, StrictModel
from sim_bridge.assets.textures import textured_quad
from sim_bridge.world.core import Mechanism, register
from sim_bridge.world.files import Positive

PIXELS_PER_MODULE = 64
QUIET_ZONE_MODULES = 1  # white margin around the black border, in marker modules
# TinyRenderer samples one texel per pixel with no anti-aliasing, so a crisp marker's edges snap
# to pixel boundaries: ±0.5 px corner error, for a 10 cm tag at 1 m up to 1.3 cm and 8° of pose
# error. A texture blurred like a lens' point spread keeps the edges' sub-pixel positions in its
# grey levels. Worst of views within 30° of the normal, 10 cm tag, 640x480, sub-pixel corners:
# 3 mm / 0.4° at 0.6 m, 9 mm / 0.7° at 1 m, 18 mm / 0.9° at 1.5 m.
BLUR_SIGMA_MODULES = 0.08


DICTIONARIES = sorted(name for name in dir(cv2.aruco)
                      if name.startswith("DICT_") and isinstance(getattr(cv2.aruco, name), int))


def dictionary_size(name: str) -> int:
    """How many markers an ArUco dictionary has (ids 0..size-1)."""
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0]


class ArucoTagParams(StrictModel):
    id: int = Field(ge=0, description="the marker's id in its dictionary, a whole number")
    size_m: Positive = Field(description="the side of the marker's black square in m")
    dictionary: str = Field("DICT_4X4_50", description="OpenCV's name of the marker's ArUco dictionary")

    @field_validator("dictionary")
    @classmethod
    def _known(cls, name: str) -> str:
        if name not in DICTIONARIES:
            close = difflib.get_close_matches(name, DICTIONARIES, n=1)
            raise ValueError(f"OpenCV has no ArUco dictionary '{name}'; "
                             + (f"did you mean '{close[0]}'?" if close else "e.g. DICT_4X4_50"))
        return name

    @model_validator(mode="after")
    def _id_in_dictionary(self) -> "ArucoTagParams":
        count = dictionary_size(self.dictionary)
        if self.id >= count:
            raise FieldError(f"must be 0..{count - 1} for {self.dictionary}, got {self.id}; give an id of "
                             f"that dictionary", "id")
        return self


def marker_image(dictionary_name: str, marker_id: int) -> tuple[np.ndarray, float]:
    """The marker with its white margin (RGB), and the ratio of its side to the black square's."""
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary_name))
    modules = dictionary.markerSize + 2  # the data bits plus the one-module black border
    side_px = modules * PIXELS_PER_MODULE
    marker = cv2.aruco.generateImageMarker(dictionary, marker_id, side_px, borderBits=1)
    pad = QUIET_ZONE_MODULES * PIXELS_PER_MODULE
    padded = cv2.copyMakeBorder(marker, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    padded = cv2.GaussianBlur(padded, (0, 0), BLUR_SIGMA_MODULES * PIXELS_PER_MODULE)
    return cv2.cvtColor(padded, cv2.COLOR_GRAY2RGB), (modules + 2 * QUIET_ZONE_MODULES) / modules


@register
class ArucoTag(Mechanism):
    """A marker of `dictionary` with `id`, its black square `size_m` on a side."""

    kind = "aruco_tag"
    Params = ArucoTagParams
    params: ArucoTagParams

    def build(self) -> None:
        self.marker_id = self.params.id
        self.size_m = self.params.size_m
        self.dictionary = self.params.dictionary
        image, ratio = marker_image(self.dictionary, self.marker_id)
        self.bodies.append(textured_quad(self.ctx.client, image, self.size_m * ratio,
                                         self.pose.xyz, self.pose.quat,
                                         f"aruco-{self.dictionary}-{self.marker_id}"))

    def state(self) -> dict[str, Any]:
        return {"id": self.marker_id, "xyz": list(self.pose.xyz), "quat": list(self.pose.quat)}
