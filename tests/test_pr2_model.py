"""The PR2 model: PyBullet and Pinocchio agree on it, and it matches docs/pr2.md."""
from __future__ import annotations

import math
from typing import Iterator

import numpy as np
import pinocchio
import pybullet as p
import pytest

from pr2_description import (
    ARM_JOINTS,
    BASE_LASER_FRAME,
    FINGER_JOINTS,
    FINGERTIP_CELL_NORMALS,
    FINGERTIP_CELLS,
    FINGERTIP_LINKS,
    FINGERTIP_PAD_CELLS,
    HEAD_CAMERA_FRAME,
    HEAD_JOINTS,
    PALM_LINKS,
    PR2_URDF,
    TOOL_FRAMES,
    TORSO_JOINT,
    TUCK_PRESETS,
    fingertip_cells,
    joint_limits,
)
from sim_bridge.robot import PR2Body, load_pr2

FK_FRAMES = [TOOL_FRAMES["left"], TOOL_FRAMES["right"], HEAD_CAMERA_FRAME]
GRAVITY = 9.81


@pytest.fixture(scope="module")
def client() -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


@pytest.fixture(scope="module")
def fixed_robot(client: int) -> PR2Body:
    return load_pr2(client, fixed_base=True)


def _link_pose(robot: PR2Body, link: str) -> tuple[np.ndarray, np.ndarray]:
    """The URDF link frame (not the CoM frame) in world coordinates: position, rotation matrix."""
    state = p.getLinkState(robot.body_id, robot.link_index[link], computeForwardKinematics=True,
                           physicsClientId=robot.client)
    rotation = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    return np.array(state[4]), rotation


def _pinocchio_q(model: pinocchio.Model, positions: dict[str, float]) -> np.ndarray:
    q = pinocchio.neutral(model)
    for name, value in positions.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:  # continuous joint: (cos, sin)
            q[joint.idx_q:joint.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            q[joint.idx_q] = value
    return q


def _random_configuration(rng: np.random.Generator) -> dict[str, float]:
    joints = [TORSO_JOINT, *HEAD_JOINTS, *ARM_JOINTS["left"], *ARM_JOINTS["right"]]
    limits = joint_limits()
    return {
        name: rng.uniform(-math.pi, math.pi) if limits[name].continuous
        else rng.uniform(limits[name].lower, limits[name].upper)
        for name in joints
    }


def test_pybullet_and_pinocchio_forward_kinematics_agree(fixed_robot: PR2Body) -> None:
    model = pinocchio.buildModelFromUrdf(str(PR2_URDF))
    data = model.createData()
    frame_ids = {name: model.getFrameId(name) for name in FK_FRAMES}
    rng = np.random.default_rng(7)
    worst_mm, worst_deg = 0.0, 0.0
    for _ in range(60):
        configuration = _random_configuration(rng)
        fixed_robot.reset_joints(configuration)
        pinocchio.forwardKinematics(model, data, _pinocchio_q(model, configuration))
        pinocchio.updateFramePlacements(model, data)
        for name, frame_id in frame_ids.items():
            position, rotation = _link_pose(fixed_robot, name)
            placement = data.oMf[frame_id]
            worst_mm = max(worst_mm, 1000.0 * np.linalg.norm(position - placement.translation))
            relative = rotation.T @ placement.rotation
            angle = math.degrees(math.acos(np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0)))
            worst_deg = max(worst_deg, angle)
    assert worst_mm <= 1.0, worst_mm
    assert worst_deg <= 0.1, worst_deg


def test_zero_pose_matches_reference(fixed_robot: PR2Body) -> None:
    fixed_robot.reset_joints({name: 0.0 for name in fixed_robot.movable_joints})
    z_arm = 0.739675 + 0.051
    for side, y in (("left", 0.188), ("right", -0.188)):
        tool, tool_rotation = _link_pose(fixed_robot, TOOL_FRAMES[side])
        np.testing.assert_allclose(tool, (0.951, y, z_arm), atol=1e-6)
        np.testing.assert_allclose(tool_rotation, np.eye(3), atol=1e-6)
        wrist, _ = _link_pose(fixed_robot, f"{side[0]}_wrist_roll_link")
        np.testing.assert_allclose(wrist, (0.771, y, z_arm), atol=1e-6)
    camera, camera_rotation = _link_pose(fixed_robot, HEAD_CAMERA_FRAME)
    np.testing.assert_allclose(camera, (-0.1461, -0.0175, 1.4131 + 0.051), atol=1e-4)
    # Optical convention: z forward (+x of the base), x right (-y), y down (-z).
    np.testing.assert_allclose(camera_rotation[:, 2], (1, 0, 0), atol=1e-6)
    np.testing.assert_allclose(camera_rotation[:, 0], (0, -1, 0), atol=1e-6)
    np.testing.assert_allclose(camera_rotation[:, 1], (0, 0, -1), atol=1e-6)
    laser, _ = _link_pose(fixed_robot, BASE_LASER_FRAME)
    np.testing.assert_allclose(laser, (0.275, 0.0, 0.303), atol=1e-6)
    fixed_robot.reset_joints({TORSO_JOINT: 0.2})
    tool, _ = _link_pose(fixed_robot, TOOL_FRAMES["left"])
    assert tool[2] == pytest.approx(z_arm + 0.2, abs=1e-6)


def test_joint_limits_are_the_reference_figures() -> None:
    limits = joint_limits()
    assert (limits["l_shoulder_pan_joint"].lower, limits["l_shoulder_pan_joint"].upper) == (-0.7146, 2.2854)
    assert (limits["r_shoulder_pan_joint"].lower, limits["r_shoulder_pan_joint"].upper) == (-2.2854, 0.7146)
    assert (limits["r_upper_arm_roll_joint"].lower, limits["r_upper_arm_roll_joint"].upper) == (-3.90, 0.80)
    assert (limits["l_upper_arm_roll_joint"].lower, limits["l_upper_arm_roll_joint"].upper) == (-0.80, 3.90)
    assert (limits[TORSO_JOINT].lower, limits[TORSO_JOINT].upper, limits[TORSO_JOINT].velocity) == (0.0, 0.33, 0.013)
    assert limits["l_elbow_flex_joint"].velocity == 3.3
    assert limits["r_wrist_flex_joint"].effort == 10.0
    assert limits["head_tilt_joint"].lower == -0.471238
    assert limits["l_forearm_roll_joint"].continuous and limits["l_forearm_roll_joint"].upper == math.inf
    assert not limits["l_wrist_flex_joint"].continuous
    for left, right in FINGER_JOINTS.values():
        for finger in (left, right):
            assert (limits[finger].lower, limits[finger].upper, limits[finger].effort) == (0.0, 0.045, 100.0)
    assert set(limits) == {TORSO_JOINT, *HEAD_JOINTS, *ARM_JOINTS["left"], *ARM_JOINTS["right"],
                           *FINGER_JOINTS["left"], *FINGER_JOINTS["right"]}


def test_pybullet_reads_the_same_limits(fixed_robot: PR2Body) -> None:
    limits = joint_limits()
    assert fixed_robot.movable_joints == list(limits)
    for name, limit in limits.items():
        info = p.getJointInfo(fixed_robot.body_id, fixed_robot.joint_index[name], physicsClientId=fixed_robot.client)
        assert (info[10], info[11]) == (limit.effort, limit.velocity)
        if not limit.continuous:
            assert (info[8], info[9]) == (limit.lower, limit.upper)


def test_tuck_presets_are_within_hard_limits() -> None:
    limits = joint_limits()
    for preset in TUCK_PRESETS.values():
        assert len(preset) == 7
        for name, value in preset.items():
            assert limits[name].lower <= value <= limits[name].upper, name
            assert limits[name].clamp(value) == value


def test_total_mass_is_close_to_the_urdf_sum(fixed_robot: PR2Body) -> None:
    masses = [p.getDynamicsInfo(fixed_robot.body_id, index, physicsClientId=fixed_robot.client)[0]
              for index in fixed_robot.link_index.values()]
    assert sum(masses) == pytest.approx(265.0, abs=3.0)


def test_pads_meet_at_gap_zero_and_open_by_the_finger_sum(fixed_robot: PR2Body) -> None:
    for side in ("left", "right"):
        l_finger, r_finger = FINGER_JOINTS[side]
        palm_position, palm_rotation = _link_pose(fixed_robot, PALM_LINKS[side])
        for q_l, q_r in ((0.0, 0.0), (0.01, 0.03), (0.045, 0.045)):
            fixed_robot.reset_joints({l_finger: q_l, r_finger: q_r})
            pad_centres = []
            for tip, pad_normal_in_palm in zip(FINGERTIP_LINKS[side], ((0, -1, 0), (0, 1, 0))):
                position, rotation = _link_pose(fixed_robot, tip)
                centres, normals = fingertip_cells(tip)
                middle_cell = 14  # centre of the 5 x 3 pad
                pad_centres.append(palm_rotation.T @ (position + rotation @ centres[middle_cell] - palm_position))
                np.testing.assert_allclose(palm_rotation.T @ rotation @ normals[middle_cell], pad_normal_in_palm,
                                           atol=1e-6)
            left_pad, right_pad = pad_centres
            assert left_pad[1] - right_pad[1] == pytest.approx(q_l + q_r, abs=1e-6)
            np.testing.assert_allclose(left_pad[[0, 2]], right_pad[[0, 2]], atol=1e-6)
            tool, _ = _link_pose(fixed_robot, TOOL_FRAMES[side])
            tool_in_palm = palm_rotation.T @ (tool - palm_position)
            assert abs(tool_in_palm[0] - left_pad[0]) < 0.015  # the tool frame is between the pads
        fixed_robot.reset_joints({l_finger: 0.0, r_finger: 0.0})


def test_fingertip_cells_lie_on_the_fingertip_box(fixed_robot: PR2Body) -> None:
    assert FINGERTIP_CELLS.shape == FINGERTIP_CELL_NORMALS.shape == (22, 3)
    np.testing.assert_allclose(np.linalg.norm(FINGERTIP_CELL_NORMALS, axis=1), 1.0)
    assert np.all(FINGERTIP_CELLS[list(FINGERTIP_PAD_CELLS), 1] == -0.015)
    for tip in FINGERTIP_LINKS["left"]:
        shape = p.getCollisionShapeData(fixed_robot.body_id, fixed_robot.link_index[tip],
                                        physicsClientId=fixed_robot.client)[0]
        half = np.array(shape[3]) / 2.0
        # pr2.urdf centres each fingertip box on its link's CoM.
        centre = np.array(p.getDynamicsInfo(fixed_robot.body_id, fixed_robot.link_index[tip],
                                            physicsClientId=fixed_robot.client)[3])
        centres, normals = fingertip_cells(tip)
        local = centres - centre
        assert np.all(np.abs(local) <= half + 1e-9)
        on_face = np.isclose(np.abs(local), half, atol=1e-6)
        for cell in range(22):
            faces = np.flatnonzero(on_face[cell])
            assert faces.size, f"cell {cell} is not on the surface"
            # The normal points out of the face (or edge) the cell sits on.
            assert np.all(np.sign(normals[cell][faces]) == np.sign(local[cell][faces]))


def test_robot_holds_its_poses_under_gravity_with_the_effort_limits() -> None:
    """A constrained base stays level and position motors bounded by the URDF efforts hold the arms.

    Without any gravity compensation, both the tucked and the untucked poses are held (the
    untucked shoulder lift needs ~26 of its 30 N·m); an arm stretched out horizontally is not
    (~49 N·m): the real PR2 has a spring counterbalance, which the simulator must model.
    """
    client = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -GRAVITY, physicsClientId=client)
        p.setTimeStep(1.0 / 240.0, physicsClientId=client)
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
        p.createMultiBody(0, plane, physicsClientId=client)
        robot = load_pr2(client, base_xyz=(1.0, -0.5, 0.0), base_yaw=0.7)
        base_position, base_orientation = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=client)
        constraint = p.createConstraint(robot.body_id, -1, -1, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0),
                                        base_position, childFrameOrientation=base_orientation,
                                        physicsClientId=client)
        p.changeConstraint(constraint, base_position, base_orientation, maxForce=1e5, physicsClientId=client)
        limits = joint_limits()
        for pose in (("l_arm_untucked", "r_arm_untucked"), ("l_arm_tucked", "r_arm_tucked")):
            targets = {TORSO_JOINT: 0.1, HEAD_JOINTS[0]: 0.3, HEAD_JOINTS[1]: 0.5,
                       **{name: 0.02 for pair in FINGER_JOINTS.values() for name in pair}}
            for preset in pose:
                targets |= TUCK_PRESETS[preset]
            robot.reset_joints(targets)
            names = list(targets)
            indices = [robot.joint_index[name] for name in names]
            p.setJointMotorControlArray(robot.body_id, indices, p.POSITION_CONTROL,
                                        targetPositions=[targets[name] for name in names],
                                        forces=[limits[name].effort for name in names], physicsClientId=client)
            for _ in range(480):
                p.stepSimulation(physicsClientId=client)
            states = p.getJointStates(robot.body_id, indices, physicsClientId=client)
            for name, state in zip(names, states):
                error = state[0] - targets[name]
                prismatic = name == TORSO_JOINT or name.endswith("finger_joint")
                tolerance = 0.001 if prismatic else math.radians(1.0)  # 1 mm or 1°
                assert abs(error) <= tolerance, (pose, name, error)
                assert abs(state[3]) <= limits[name].effort + 1e-6, (pose, name, state[3])
            position, orientation = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=client)
            np.testing.assert_allclose(position, base_position, atol=1e-3)
            w = abs(p.getDifferenceQuaternion(base_orientation, orientation, physicsClientId=client)[3])
            tilt = math.degrees(2.0 * math.acos(min(1.0, w)))
            assert tilt < 0.2, (pose, tilt)
    finally:
        p.disconnect(client)


def test_an_outstretched_arm_needs_the_counterbalance() -> None:
    """The PR2's shoulder lift is spring-counterbalanced; the 30 N·m motor alone cannot hold the arm
    out horizontally, so the simulator must compensate arm gravity to reach at the figures of docs/pr2.md §Arms."""
    model = pinocchio.buildModelFromUrdf(str(PR2_URDF))
    gravity = pinocchio.computeGeneralizedGravity(model, model.createData(), pinocchio.neutral(model))
    shoulder_lift = model.joints[model.getJointId("l_shoulder_lift_joint")].idx_v
    assert abs(gravity[shoulder_lift]) > joint_limits()["l_shoulder_lift_joint"].effort


def test_base_laser_plane_is_clear_of_the_robot(fixed_robot: PR2Body) -> None:
    """The base laser (±2.2689 rad, docs/pr2.md §Base laser) sees past the robot's own body in its usual poses."""
    angles = np.linspace(-2.2689, 2.2689, 640)
    for pose in ({}, TUCK_PRESETS["l_arm_tucked"] | TUCK_PRESETS["r_arm_tucked"],
                 TUCK_PRESETS["l_arm_untucked"] | TUCK_PRESETS["r_arm_untucked"]):
        fixed_robot.reset_joints({name: 0.0 for name in fixed_robot.movable_joints} | pose)
        origin, rotation = _link_pose(fixed_robot, BASE_LASER_FRAME)
        ends = [origin + rotation @ (10.0 * np.array((math.cos(a), math.sin(a), 0.0))) for a in angles]
        hits = p.rayTestBatch([origin] * len(ends), ends, physicsClientId=fixed_robot.client)
        assert not [hit for hit in hits if hit[0] == fixed_robot.body_id]


def test_head_camera_does_not_see_its_own_head(fixed_robot: PR2Body) -> None:
    """With the 640 × 480, fy 525 pinhole, the Kinect's view is free of the robot at the zero pose."""
    fixed_robot.reset_joints({name: 0.0 for name in fixed_robot.movable_joints})
    eye, rotation = _link_pose(fixed_robot, HEAD_CAMERA_FRAME)
    view = p.computeViewMatrix(eye, eye + rotation[:, 2], -rotation[:, 1], physicsClientId=fixed_robot.client)
    vertical_fov = math.degrees(2.0 * math.atan(240.0 / 525.0))
    projection = p.computeProjectionMatrixFOV(vertical_fov, 640 / 480, 0.01, 10.0, physicsClientId=fixed_robot.client)
    _, _, _, _, segmentation = p.getCameraImage(160, 120, view, projection, renderer=p.ER_TINY_RENDERER,
                                                physicsClientId=fixed_robot.client)
    assert np.all(np.asarray(segmentation) < 0)


def test_the_description_reads_the_urdf_as_the_urdf_says() -> None:
    """pr2_description reads everything off one Pinocchio model; a second reading (ElementTree,
    here only) must agree on every joint, link, limit and edge."""
    import xml.etree.ElementTree as ET

    import pr2_description

    root = ET.parse(PR2_URDF).getroot()
    joints = root.findall("joint")
    assert set(pr2_description.joint_tree()) == {
        (j.find("parent").get("link"), j.find("child").get("link"), j.get("type") == "fixed") for j in joints}
    assert pr2_description.link_names() == {link.get("name") for link in root.findall("link")}
    limits = joint_limits()
    movable = [j for j in joints if j.get("type") != "fixed"]
    assert set(limits) == {j.get("name") for j in movable}
    for joint in movable:
        spec, got = joint.find("limit"), limits[joint.get("name")]
        assert (got.velocity, got.effort) == (float(spec.get("velocity")), float(spec.get("effort")))
        if joint.get("type") == "continuous":
            assert got.continuous and got.lower == -math.inf and got.upper == math.inf
        else:
            assert (got.lower, got.upper) == (float(spec.get("lower")), float(spec.get("upper")))
    for side, prefix in (("left", "l"), ("right", "r")):
        chain, link = [], f"{prefix}_wrist_roll_link"
        parents = {j.find("child").get("link"): j for j in joints}
        while link != "torso_lift_link":
            if parents[link].get("type") != "fixed":
                chain.insert(0, parents[link].get("name"))
            link = parents[link].find("parent").get("link")
        assert ARM_JOINTS[side] == chain
