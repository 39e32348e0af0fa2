# Rocker (1), as a participant built it: the closed hand rolled 90 deg (fingers one above the
# other) presses straight in and deeper than the shipped press. On and off are the same press at
# different points: the learner finds where each works.
# User-style pair (thesis tables 11 and 12): see experiments/pairs.py.
format: 1
name: living_rocker_flat_on
description: press the living room rocker with the rolled closed hand where the learner picks (lamp on)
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
    params: {action: living_rocker_flat_on, mode: execute, verify: rocker_switch, complement: living_rocker_flat_off,
             side: right, offset: 0}
    machine:
      start: press
      outcomes: [succeeded, aborted]
      states:
        press:
          block: velocity_priority
          params:
            frame: task_frame
            allow_skipped: 1
            waypoints:
              - {arm: right, x: 0.15, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 3.0}
              - {arm: right, x: 0.05, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 1.5}
              - {arm: right, x: -0.015, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 1.5}
              - {arm: right, x: 0.15, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 2.0}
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
