# Flip a wall light switch (thesis Figure 4): situate in front of it, raise the torso, make a
# finger of the closed right gripper, swipe the lever down past its centre to its stop, slide
# out over its tip, back off, tuck. The finger stays 2.5 cm out from the plate: closer, it
# presses on the plate and cannot slide. Run it on a deployment, e.g. `rosco run --deployment living_light`.
format: 1
name: light_switch
description: switch the light off, the lever at the task frame's origin (down is off)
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
    transitions: {succeeded: swipe, aborted: aborted}
  swipe:
    block: velocity_priority
    params:
      frame: task_frame
      waypoints:
        - {arm: right, x: 0.15, y: 0.0, z: 0.06, yaw: 180, time: 3.0}
        - {arm: right, x: 0.025, y: 0.0, z: 0.06, yaw: 180, time: 2.0}
        - {arm: right, x: 0.025, y: 0.0, z: 0.0, yaw: 180, time: 1.0}
        - {arm: right, x: 0.07, y: 0.0, z: 0.0, yaw: 180, time: 1.0}
        - {arm: right, x: 0.10, y: 0.0, z: -0.05, yaw: 180, time: 1.0}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
