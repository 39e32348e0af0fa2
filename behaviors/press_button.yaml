# Press a wall push button (the closet's, which unlocks its door): situate in front of it, raise
# the torso, make a finger of the closed right gripper, push the cap in through its 8 mm of travel
# (the arm is compliant: past the bottom it only pushes harder, up to its effort cap), back off,
# tuck. Run it on a deployment, e.g. `rosco run --deployment closet_button`.
format: 1
name: press_button
description: press the push button whose face is the task frame's origin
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
    transitions: {succeeded: press, aborted: aborted}
  press:
    # allow_skipped: the third waypoint lies 1.5 cm inside the button's face: the press, which the
    # button's travel ends before the finger gets there: that waypoint is never reached.
    block: velocity_priority
    params:
      frame: task_frame
      allow_skipped: 1
      waypoints:
        - {arm: right, x: 0.15, y: 0.0, z: 0.0, yaw: 180, time: 3.0}
        - {arm: right, x: 0.05, y: 0.0, z: 0.0, yaw: 180, time: 1.5}
        - {arm: right, x: -0.015, y: 0.0, z: 0.0, yaw: 180, time: 1.5}
        - {arm: right, x: 0.15, y: 0.0, z: 0.0, yaw: 180, time: 2.0}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
