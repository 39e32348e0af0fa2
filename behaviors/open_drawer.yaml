# Open a drawer by its handle (thesis Figure 4): the task frame is defined by the tag on the
# chest (deployment bedroom_drawers): situate, open the gripper, reach the handle, close on
# it, freeze where the gripper is and pull straight out in that frozen frame, let go, back off.
format: 1
name: open_drawer
description: open the drawer whose handle is at the task frame's origin
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: stubs/situate.yaml}
    transitions: {succeeded: open_gripper, aborted: aborted}
  open_gripper:
    block: gripper
    params: {side: right, opening: 8, effort: 50}
    transitions: {succeeded: reach, aborted: aborted}
  reach:
    block: position_priority
    params: {side: right, frame: task_frame, x: 0.02, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.05, timeout: 20}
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
    block: gripper
    params: {side: right, opening: 8, effort: 50}
    transitions: {succeeded: back_off, aborted: aborted}
  back_off:
    block: velocity_priority
    params:
      frame: r_gripper_tool_frame
      waypoints:
        - {arm: right, x: -0.10, time: 1.0}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
