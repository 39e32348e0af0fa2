# Open a drawer by its handle (thesis Figure 4): the task frame is defined by the tag on the
# chest (deployment bedroom_drawers): situate, step back so the arm can pull the drawer toward
# it, open the gripper, bring the hand level in front of the handle (joint space), reach the
# handle in a straight line, close on it, freeze where the gripper is and pull straight out in
# that frozen frame, let go, back the base away, tuck. In the simulated home:
#   ROSCO_START_POSE=bedroom_drawers rosco run --deployment bedroom_drawers --launch default
format: 1
name: open_drawer
description: open the drawer whose handle is at the task frame's origin
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: stubs/situate.yaml}
    transitions: {succeeded: stand_back, aborted: aborted}
  stand_back:
    # 82 cm from the handle: the tool frame works 50..90 cm ahead of the base, so the arm can
    # reach the handle here and still pull the drawer 28 cm toward the robot.
    block: navigate_refined
    params: {frame: task_frame, x: 0.82, y: -0.18, yaw: 180, timeout: 30}
    transitions: {succeeded: open_gripper, aborted: aborted, timed_out: aborted}
  open_gripper:
    block: gripper
    params: {side: right, opening: 8, effort: 50}
    transitions: {succeeded: pregrasp, aborted: aborted}
  pregrasp:
    # The hand level, fingers one above the other, about 14 cm in front of the handle.
    block: joint_sequence
    params:
      key_frames:
        - {right: [-27.2, 10.1, -54.4, -97.5, -171.5, -69.8, -39.0], time: 4.0}
    transitions: {succeeded: approach, aborted: aborted}
  approach:
    block: position_priority
    params: {side: right, frame: task_frame, x: 0.12, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.05, timeout: 15}
    transitions: {succeeded: reach, timed_out: reach, aborted: aborted}
  reach:
    # Straight in around the bar; if the fingertips touch the front first, grasp from there.
    block: position_priority
    params: {side: right, frame: task_frame, x: 0.0, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.03, timeout: 15}
    transitions: {succeeded: grasp, timed_out: grasp, aborted: aborted}
  grasp:
    block: gripper
    params: {side: right, opening: 0, effort: 60}
    transitions: {succeeded: hold_here, aborted: aborted}
  hold_here:
    block: freeze_frame
    params: {source: r_gripper_tool_frame, parent: odom}
    transitions: {succeeded: pull, aborted: aborted}
  pull:
    block: velocity_priority
    params:
      frame: hold_here
      max_effort: 20
      waypoints:
        - {arm: right, x: -0.10, time: 1.5}
        - {arm: right, x: -0.20, time: 1.5}
        - {arm: right, x: -0.28, time: 1.5}
    transitions: {succeeded: let_go, aborted: aborted}
  let_go:
    # Open enough to clear the bar (1.4 cm), not so far that a fingertip drags on the front.
    block: gripper
    params: {side: right, opening: 6, effort: 50}
    transitions: {succeeded: back_off, aborted: aborted}
  back_off:
    # The arm is near the inner edge of its reach: back the base away to slide the open
    # fingers off the handle.
    block: navigate_refined
    params: {frame: base_footprint, x: -0.2, timeout: 15}
    transitions: {succeeded: tuck_arms, aborted: aborted, timed_out: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
