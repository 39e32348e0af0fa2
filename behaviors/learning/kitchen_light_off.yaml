# Switch the kitchen light off where the learner says (thesis chapter 6): the light_switch
# behavior's swipe on the big toggle (a lever 1.4 cm wide, 3.6 cm long) inside a `learning`
# container, with switching it on as its complement. The situating states stay outside the
# container; the finger is made before the scan, and the arm goes back to where it was, so the
# "before" and "after" images differ only by the light. The kitchen light starts on.
# Unlike living_light's swipe, the finger slides 3.5 cm out from the learned point, not 2.5 (its
# end, 1.9 cm ahead of the tool frame, stays 1.6 cm out; the big toggle's tip stands 4.5 cm off
# the wall), and sweeps on to 1.5 cm below the point, not level with it: with the model's swipe,
# tries at points a few millimetres above the hinge, or behind the plate's face, left the light as
# it was.
# Deploy: `rosco learn init behaviors/learning/kitchen_light_off.yaml --deployment kitchen_light`
# (and kitchen_light_on.yaml); train it with `rosco learn practice kitchen_light_off` (docs/learning.md).
format: 1
name: kitchen_light_off
description: switch the light off at the point the learner picks on the big toggle (down is off)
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
    transitions: {succeeded: learned_swipe, aborted: aborted}
  learned_swipe:
    block: learning
    params: {action: kitchen_light_off, mode: execute, verify: light_switch, complement: kitchen_light_on,
             side: right, offset: 0}
    machine:
      start: swipe
      outcomes: [succeeded, aborted]
      states:
        swipe:
          block: velocity_priority
          params:
            frame: task_frame
            allow_skipped: 5
            waypoints:
              - {arm: right, x: 0.15, y: 0.0, z: 0.06, yaw: 180, time: 3.0}
              - {arm: right, x: 0.035, y: 0.0, z: 0.06, yaw: 180, time: 2.0}
              - {arm: right, x: 0.035, y: 0.0, z: -0.015, yaw: 180, time: 1.5}
              - {arm: right, x: 0.07, y: 0.0, z: -0.015, yaw: 180, time: 1.0}
              - {arm: right, x: 0.10, y: 0.0, z: -0.05, yaw: 180, time: 1.0}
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
