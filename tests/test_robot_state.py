"""robot_state's two halves: one forward kinematics pass for every edge, and sending only the
edges that moved (with keep-alives, and the held value before a motion so tf interpolates right)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from pr2_description import ARM_JOINTS, TUCK_PRESETS
from rosco.frames import KEEPALIVE_S, ChangedEdges
from services.robot_state import RobotModel


def test_edge_poses_match_pinocchio_frame_by_frame():
    """The batched pass gives what a per-edge placement does, continuous joints included."""
    model = RobotModel()
    names = [*ARM_JOINTS["left"], "torso_lift_joint", "l_gripper_joint"]    # the gap is not a model joint
    values = [*TUCK_PRESETS["l_arm_tucked"].values(), 0.2, 0.05]
    values[4] += 7.0                                                       # forearm roll turns past 2 pi
    model.set_positions(names, values)
    which = np.arange(len(model.edges))
    xyz, quat = model.edge_poses(which)
    frames = model.model
    for k, (parent, child, _) in enumerate(model.edges):
        placement = model.data.oMf[frames.getFrameId(parent)].actInv(model.data.oMf[frames.getFrameId(child)])
        assert np.allclose(xyz[k], placement.translation, atol=1e-12)
        assert np.allclose(Rotation.from_quat(quat[k]).as_matrix(), placement.rotation, atol=1e-9)
    roll = frames.joints[frames.getJointId("l_forearm_roll_joint")].idx_q
    assert np.allclose(model.q[roll:roll + 2], [np.cos(values[4]), np.sin(values[4])])
    assert model.q[frames.joints[frames.getJointId("torso_lift_joint")].idx_q] == 0.2
    pin.framesForwardKinematics(frames, model.data, model.q)


def quats(*degrees: float) -> np.ndarray:
    return Rotation.from_euler("z", np.array(degrees)[:, None], degrees=True).as_quat()


def test_only_moved_edges_are_sent_and_still_ones_at_the_keepalive():
    edges = ChangedEdges(2)
    xyz = np.zeros((2, 3))
    first = edges.select(0.0, xyz, quats(0, 0))
    assert [(i, t) for i, t, _, _ in first] == [(0, 0.0), (1, 0.0)]            # everything once
    assert edges.select(0.02, xyz, quats(0, 0)) == []                         # nothing moved
    moved = xyz.copy()
    moved[1, 0] = 1e-3
    assert [(i, t) for i, t, _, _ in edges.select(0.04, moved, quats(0, 0))] == [(1, 0.02), (1, 0.04)]
    assert [(i, t) for i, t, _, _ in edges.select(0.06, moved, quats(0, 5))] == [(1, 0.06)]   # turning
    due = edges.select(KEEPALIVE_S + 0.001, moved, quats(0, 5))
    assert [i for i, _, _, _ in due] == [0]                                   # 0 is due, 1 was just sent


def test_the_held_value_comes_first_when_an_edge_starts_moving():
    """Still from 0 to 0.1 s, then moving: the listener gets the still value at 0.08 s, so a lookup
    at 0.09 s finds the arm where it was, not half way to where it is at 0.1 s."""
    edges = ChangedEdges(1)
    still = np.zeros((1, 3))
    for stamp in (0.0, 0.02, 0.04, 0.06, 0.08):
        edges.select(stamp, still, quats(0))
    sent = edges.select(0.1, np.array([[0.05, 0.0, 0.0]]), quats(0))
    assert [(t, p[0]) for _, t, p, _ in sent] == [(0.08, 0.0), (0.1, 0.05)]
