# Turn a rocker switch on: situate in front of it, raise the torso, make a finger of the closed
# right gripper, press the rocker's top half in 1.2 cm above the plate's centre (inside the top
# half of both the decora rocker, 6.6 cm tall, and the mini one, 3.4 cm), back off, tuck.
# Pressing the bottom half (z -0.012) turns it off.
# Run it on a deployment, e.g. `rosco run --deployment living_rocker`.
format: 1
name: rocker_switch
description: press the top half of the rocker switch at the task frame's origin (turns it on)
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: stubs/situate.yaml}
    transitions: {succeeded: raise_torso, aborted: aborted}
  raise_torso:
    block: spine
    params: {height: 20}
    transitions: {succeeded: make_finger, aborted: aborted}
  make_finger:
    block: gripper
    params: {side: right, opening: 0, effort: 40}
    transitions: {succeeded: press_top, aborted: aborted}
  press_top:
    # allow_skipped: the third waypoint lies 1 cm inside the rocker's face: the press, which the
    # rocker's stop ends before the finger gets there: that waypoint is never reached.
    block: velocity_priority
    params:
      frame: task_frame
      allow_skipped: 1
      waypoints:
        - {arm: right, x: 0.15, y: 0.0, z: 0.012, yaw: 180, time: 3.0}
        - {arm: right, x: 0.05, y: 0.0, z: 0.012, yaw: 180, time: 1.5}
        - {arm: right, x: -0.01, y: 0.0, z: 0.012, yaw: 180, time: 1.5}
        - {arm: right, x: 0.15, y: 0.0, z: 0.012, yaw: 180, time: 2.0}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
