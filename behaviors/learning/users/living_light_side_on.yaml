# Switch (1)'s complement, built the same way: the side of the closed hand sweeps up.
# User-style pair (thesis tables 11 and 12): see experiments/pairs.py.
format: 1
name: living_light_side_on
description: switch the living room light on with the side of the closed hand, swept up through the toggle
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: ../../stubs/situate.yaml}
    transitions: {succeeded: raise_torso, aborted: aborted}
  raise_torso:
    block: spine
    params: {height: 20}
    transitions: {succeeded: shape_hand, aborted: aborted}
  shape_hand:
    block: gripper
    params: {side: right, opening: 0, effort: 40}
    transitions: {succeeded: learned, aborted: aborted}
  learned:
    block: learning
    params: {action: living_light_side_on, mode: execute, verify: light_switch, complement: living_light_side_off,
             side: right, offset: 0}
    machine:
      start: sweep
      outcomes: [succeeded, aborted]
      states:
        sweep:
          block: velocity_priority
          params:
            frame: task_frame
            allow_skipped: 5
            waypoints:
              - {arm: right, x: 0.15, y: 0.0, z: -0.08, roll: 90, yaw: 180, time: 3.0}
              - {arm: right, x: 0.02, y: 0.0, z: -0.08, roll: 90, yaw: 180, time: 2.0}
              - {arm: right, x: 0.02, y: 0.0, z: 0.02, roll: 90, yaw: 180, time: 1.5}
              - {arm: right, x: 0.08, y: 0.0, z: 0.02, roll: 90, yaw: 180, time: 1.0}
              - {arm: right, x: 0.12, y: 0.0, z: 0.06, roll: 90, yaw: 180, time: 1.0}
          transitions: {succeeded: back, aborted: back}
        back:
          block: tuck
          params: {left: true, right: false}
          transitions: {succeeded: succeeded, aborted: aborted}
    transitions: {succeeded: tuck_arms, failed: tuck_arms_after_failure, nothing_to_try: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
  tuck_arms_after_failure:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: aborted, aborted: aborted}
