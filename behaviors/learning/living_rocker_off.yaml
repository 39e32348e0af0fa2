# Turn the living room's decora rocker off where the learner says (thesis chapter 6).
# Pressing the bottom half in turns it off. (trial file)
format: 1
name: living_rocker_off
description: press the bottom half of the rocker at the point the learner picks (turns it off)
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: ../stubs/situate.yaml}
    transitions: {succeeded: raise_torso, aborted: aborted}
  raise_torso:
    block: spine
    params: {height: 20}
    transitions: {succeeded: make_finger, aborted: aborted}
  make_finger:
    block: gripper
    params: {side: right, opening: 0, effort: 40}
    transitions: {succeeded: learned_press, aborted: aborted}
  learned_press:
    block: learning
    params: {action: living_rocker_off, mode: execute, verify: rocker_switch, complement: living_rocker_on,
             side: right, offset: 0}
    machine:
      start: press
      outcomes: [succeeded, aborted]
      states:
        press:
          # rocker_switch.yaml's press, 1.2 cm below the learned point; the third waypoint lies 1 cm
          # inside the rocker's face, which the rocker's stop keeps the finger from reaching.
          block: velocity_priority
          params:
            frame: task_frame
            allow_skipped: 1
            waypoints:
              - {arm: right, x: 0.15, y: 0.0, z: -0.012, yaw: 180, time: 3.0}
              - {arm: right, x: 0.05, y: 0.0, z: -0.012, yaw: 180, time: 1.5}
              - {arm: right, x: -0.01, y: 0.0, z: -0.012, yaw: 180, time: 1.5}
              - {arm: right, x: 0.15, y: 0.0, z: -0.012, yaw: 180, time: 2.0}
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
