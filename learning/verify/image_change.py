"""light_switch and rocker_switch: the room's light changed, so the head camera's image did.

The thesis' score (reference/learning.md): |mean(before) - mean(after)| / 255 over every pixel
and channel, with the head held still. Its thresholds were 0.016-0.03 for toggles and 0.025 for
rockers; the defaults here are those.
"""
from __future__ import annotations

import numpy as np

from learning.verify import Snapshot, Threshold, Verdict, Verifier, register


def mean_intensity_change(before: np.ndarray, after: np.ndarray) -> float:
    """|mean(before) - mean(after)| / 255 over all pixels and channels (0 = no change, 1 = black to white)."""
    if before.shape != after.shape:
        raise ValueError(f"the before and after images differ in size: {before.shape} and {after.shape}")
    return abs(float(before.mean()) - float(after.mean())) / 255.0


def _judge_change(before: Snapshot, after: Snapshot, params: dict[str, float]) -> Verdict:
    change = mean_intensity_change(before.rgb, after.rgb)
    darker = after.rgb.mean() < before.rgb.mean()
    way = "darker" if darker else "brighter"
    if change >= params["min_change"]:
        return Verdict(True, change, f"the image got {change:.3f} {way} (>= {params['min_change']:g}): the light changed")
    return Verdict(False, change, f"the image changed by {change:.3f} (< {params['min_change']:g}): "
                                  f"the light did not change")


def _change_threshold(default: float) -> Threshold:
    return Threshold("min_change", "of full scale", default, 0.001, 0.5,
                     "the least change of the image's mean intensity that counts as the light changing")


light_switch = register(Verifier(
    "light_switch", "a toggle or paddle switch: the head camera's image brightens or darkens",
    ("rgb",), (_change_threshold(0.016),), _judge_change))

rocker_switch = register(Verifier(
    "rocker_switch", "a rocker switch: the head camera's image brightens or darkens",
    ("rgb",), (_change_threshold(0.025),), _judge_change))
