"""drawer_pull and drawer_push: the drawer moved with the hand.

Pull (thesis): the gripper closed on the handle and pulled back; it still holds the handle
(its gap stays above a few millimetres, not closed on nothing) and the hand travelled at least
the pull distance. Push: the fingertips were in contact at the start and still are at the end,
and the hand travelled at least the push distance from where contact began.
"""
from __future__ import annotations

import numpy as np

from learning.verify import Snapshot, Threshold, Verdict, Verifier, register


def _travel(before: Snapshot, after: Snapshot) -> float:
    return float(np.linalg.norm(np.asarray(after.tool_xyz, dtype=float) - np.asarray(before.tool_xyz, dtype=float)))


def _judge_pull(before: Snapshot, after: Snapshot, params: dict[str, float]) -> Verdict:
    travel, gap = _travel(before, after), after.gripper_gap_m
    if gap <= params["min_gap_m"]:
        return Verdict(False, gap, f"the gripper closed to {gap * 1000:.1f} mm (<= {params['min_gap_m'] * 1000:g} mm): "
                                   f"it lost the handle")
    if travel < params["min_pull_m"]:
        return Verdict(False, travel, f"the hand moved {travel * 100:.1f} cm (< {params['min_pull_m'] * 100:g} cm): "
                                      f"the drawer did not come out")
    return Verdict(True, travel, f"holding the handle ({gap * 1000:.1f} mm) after pulling {travel * 100:.1f} cm")


def _judge_push(before: Snapshot, after: Snapshot, params: dict[str, float]) -> Verdict:
    travel = _travel(before, after)
    if not before.in_contact:
        return Verdict(False, 0.0, "the fingertips never touched the drawer")
    if not after.in_contact:
        return Verdict(False, travel, f"contact was lost after {travel * 100:.1f} cm")
    if travel < params["min_push_m"]:
        return Verdict(False, travel, f"the hand pushed {travel * 100:.1f} cm in contact "
                                      f"(< {params['min_push_m'] * 100:g} cm): the drawer did not move")
    return Verdict(True, travel, f"pushed {travel * 100:.1f} cm in contact")


drawer_pull = register(Verifier(
    "drawer_pull", "a drawer pulled open by its handle: still held after the pull",
    ("gripper_gap_m", "tool_xyz"),
    (Threshold("min_gap_m", "m", 0.004, 0.0, 0.05, "a gap at or below this is a gripper closed on nothing"),
     Threshold("min_pull_m", "m", 0.10, 0.01, 0.5, "the least distance the hand travelled holding the handle")),
    _judge_pull))

drawer_push = register(Verifier(
    "drawer_push", "a drawer pushed shut: the fingertips stay in contact over the push",
    ("tool_xyz", "in_contact"),
    (Threshold("min_push_m", "m", 0.08, 0.01, 0.5, "the least distance pushed while in contact"),),
    _judge_push))
