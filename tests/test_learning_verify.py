"""Verification functions judged on real snapshots of the simulator: head camera images from the
bridge's snapshot, gripper gaps, fingertip pressures and tool frames from its joint states."""
from __future__ import annotations

from typing import Iterator

import numpy as np
import pinocchio as pin
import pytest

from learning.verify import Snapshot, verifier
from pr2_description import TOOL_FRAMES, configuration, model
from rosco.errors import UserError
from rosco.images import decode_rgb
from sim_bridge.bridge import SimBridge

CONTACT_N = 0.5       # force above its quiet baseline with which a fingertip presses on something


def run_for(sim: SimBridge, seconds: float) -> None:
    for _ in range(int(round(seconds / sim.dt))):
        sim.step()


def head_image(sim: SimBridge) -> np.ndarray:
    return decode_rgb(sim.snapshot("head_rgbd", with_depth=False).rgb.data)


def fingertip_forces(sim: SimBridge, side: str = "right") -> np.ndarray:
    """Each fingertip's summed cell readings (N), offsets included, as the arrays report them."""
    return np.array([float(cells.sum()) for cells in sim.grippers[side].pressures()])


def hand_snapshot(sim: SimBridge, quiet: np.ndarray, side: str = "right") -> Snapshot:
    """What the robot's own sensors say of its hand: the finger gap and the tool frame (forward
    kinematics of the joint states, in the base frame) and whether both fingertips press (above
    their `quiet` readings, taken while they touched nothing)."""
    states = sim.joint_states()
    m = model()
    data = m.createData()
    q, _ = configuration(dict(zip(states.name, states.position)))
    pin.framesForwardKinematics(m, data, q)
    tool = data.oMf[m.getFrameId(TOOL_FRAMES[side])].translation.copy()
    pressing = bool(np.all(fingertip_forces(sim, side) - quiet > CONTACT_N))
    return Snapshot(gripper_gap_m=sim.grippers[side].gap(), tool_xyz=tool, in_contact=pressing)


@pytest.fixture(scope="module")
def at_the_switch() -> Iterator[SimBridge]:
    sim = SimBridge(None, seed=3, start_pose="living_light")
    run_for(sim, 0.5)
    yield sim
    sim.close()


def test_the_light_switch_verdict_follows_the_room_light(at_the_switch):
    sim = at_the_switch
    pose = sim.base.true_pose()
    room = sim.home.room_at(pose.x, pose.y)
    assert room is not None and room.light_on
    before = Snapshot(rgb=head_image(sim))
    unchanged = Snapshot(rgb=head_image(sim))
    room.light_on = False
    try:
        after = Snapshot(rgb=head_image(sim))
    finally:
        room.light_on = True
    toggle, rocker = verifier("light_switch"), verifier("rocker_switch")
    off = toggle(before, after)
    assert off.success and "darker" in off.text, off
    assert off.reading > 0.05
    still = toggle(before, unchanged)
    assert not still.success and still.reading < 0.016, still
    assert not rocker(before, unchanged).success
    assert toggle(after, before).success and "brighter" in toggle(after, before).text
    assert not toggle(before, after, {"min_change": 0.5}).success    # a threshold above the change


def test_the_rocker_verdict_sees_the_lamp_its_rocker_switches():
    """The living room rocker switches the floor lamp, not the ceiling light: what the head camera
    sees must still change enough for the rocker's threshold."""
    sim = SimBridge(None, seed=3, start_pose="living_rocker")
    try:
        run_for(sim, 0.5)
        pose = sim.base.true_pose()
        room = sim.home.room_at(pose.x, pose.y)
        assert room is not None and room.light_on and room.lamps == {"floor_lamp": False}
        before = Snapshot(rgb=head_image(sim))
        room.lamps["floor_lamp"] = True
        after = Snapshot(rgb=head_image(sim))
    finally:
        sim.close()
    verdict = verifier("rocker_switch")(before, after)
    assert verdict.success and "brighter" in verdict.text, verdict
    assert 0.025 < verdict.reading < 0.2, verdict


def test_drawer_verdicts_rest_on_the_gripper_and_the_hand():
    sim = SimBridge(None, seed=1, start_pose="person", start_holding="right:pill_box")
    try:
        run_for(sim, 1.0)                                # held out between the open fingers
        quiet = np.mean([fingertip_forces(sim) for _ in range(10)], axis=0)
        run_for(sim, 3.0)                                # the gripper closes on the box
        before = hand_snapshot(sim, quiet)
        assert 0.05 < before.gripper_gap_m < 0.07 and before.in_contact
        sim.servos.command(["r_shoulder_lift_joint"], [0.6], [0.0], [0.0])
        run_for(sim, 2.0)
        after = hand_snapshot(sim, quiet)
        pull, push = verifier("drawer_pull"), verifier("drawer_push")
        held = pull(before, after)
        assert held.success and held.reading >= 0.10, held
        assert push(before, after).success
        assert not pull(before, after, {"min_pull_m": 0.45}).success          # not that far
        # The left gripper closes on nothing and its arm moves the same way: no handle held.
        quiet_left = np.mean([fingertip_forces(sim, "left") for _ in range(10)], axis=0)
        sim.grippers["left"].command(0.0, 50.0)
        run_for(sim, 2.0)
        empty_before = hand_snapshot(sim, quiet_left, "left")
        sim.servos.command(["l_shoulder_lift_joint"], [0.6], [0.0], [0.0])
        run_for(sim, 2.0)
        empty_after = hand_snapshot(sim, quiet_left, "left")
        lost = pull(empty_before, empty_after)
        assert not lost.success and "lost the handle" in lost.text, lost
        assert not push(empty_before, empty_after).success and not empty_before.in_contact
    finally:
        sim.close()


def test_a_verification_function_names_what_is_wrong():
    with pytest.raises(UserError, match=r"no verification function 'light_swich'; did you mean 'light_switch'"):
        verifier("light_swich")
    with pytest.raises(UserError, match=r"has no threshold 'min_chnage'; did you mean 'min_change'"):
        verifier("light_switch")(Snapshot(rgb=np.zeros((2, 2, 3))), Snapshot(rgb=np.zeros((2, 2, 3))),
                                 {"min_chnage": 0.1})
    with pytest.raises(UserError, match=r"min_change must be a number from 0.001 to 0.5"):
        verifier("light_switch").parameters({"min_change": 2})
    with pytest.raises(ValueError, match=r"needs the rgb of the before snapshot"):
        verifier("rocker_switch")(Snapshot(), Snapshot(rgb=np.zeros((2, 2, 3))))
