# Switch the floor lamp off with the living room's rocker, where the learner says (thesis
# chapter 6): the rocker_switch behavior's press inside a `learning` container, with switching
# it on as its complement. The user's rough point is the plate's centre, the middle of the
# rocker, where a press is unreliable: the learner finds the bottom half. The situating states
# stay outside the container; the finger is made before the scan, and the arm goes back to where
# it was, so the "before" and "after" images differ only by the lamp. Train it with `rosco learn
# practice living_rocker_off` (see docs/learning.md).
format: 1
name: living_rocker_off
description: press the rocker where the learner picks (its bottom half turns the floor lamp off)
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
          # allow_skipped: the third waypoint lies 1 cm inside the surface: the rocker's stop (or
          # the plate) ends the press before the finger gets there.
          block: velocity_priority
          params:
            frame: task_frame
            allow_skipped: 1
            waypoints:
              - {arm: right, x: 0.15, y: 0.0, z: 0.0, yaw: 180, time: 3.0}
              - {arm: right, x: 0.05, y: 0.0, z: 0.0, yaw: 180, time: 1.5}
              - {arm: right, x: -0.01, y: 0.0, z: 0.0, yaw: 180, time: 1.5}
              - {arm: right, x: 0.15, y: 0.0, z: 0.0, yaw: 180, time: 2.0}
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
