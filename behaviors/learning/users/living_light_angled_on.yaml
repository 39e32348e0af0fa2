# Switch (2)'s complement, built the same way: the half-open hand at an angle pushes the toggle up.
# User-style pair (thesis tables 11 and 12): see experiments/pairs.py.
format: 1
name: living_light_angled_on
description: switch the living room light on with the half-open hand, coming in at an angle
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
    params: {side: right, opening: 3, effort: 40}
    transitions: {succeeded: learned, aborted: aborted}
  learned:
    block: learning
    params: {action: living_light_angled_on, mode: execute, verify: light_switch, complement: living_light_angled_off,
             side: right, offset: 1}
    machine:
      start: push_up
      outcomes: [succeeded, aborted]
      states:
        push_up:
          block: velocity_priority
          params:
            frame: task_frame
            allow_skipped: 5
            waypoints:
              - {arm: right, x: 0.15, y: -0.03, z: -0.06, yaw: 160, time: 3.0}
              - {arm: right, x: 0.015, y: 0.0, z: -0.06, yaw: 160, time: 2.0}
              - {arm: right, x: 0.015, y: 0.0, z: 0.01, yaw: 160, time: 1.5}
              - {arm: right, x: 0.1, y: -0.03, z: 0.01, yaw: 160, time: 1.5}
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
