# Switch the bedroom light on where the learner says (thesis chapter 6): the light_switch
# behavior's swipe, upward, on the paddle inside a `learning` container, with switching it off
# as its complement. The situating states stay outside the container; the finger is made before
# the scan, and the arm goes back to where it was, so the "before" and "after" images differ
# only by the light.
# Unlike living_light's swipe, the finger slides 3.5 cm out from the learned point, not 2.5 (its
# end, 1.9 cm ahead of the tool frame, stays 1.6 cm out; the paddle's tip stands 3.9 cm off the
# wall), and sweeps on to 1.5 cm above the point, not level with it: with the model's swipe, tries
# at points a few millimetres below the hinge, or behind the plate's face, left the light as it
# was.
# Deploy: `rosco learn init behaviors/learning/bedroom_light_on.yaml --deployment bedroom_light`
# (and bedroom_light_off.yaml); train it with `rosco learn practice bedroom_light_off` (docs/learning.md).
format: 1
name: bedroom_light_on
description: switch the light on at the point the learner picks on the paddle (up is on)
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
    params: {action: bedroom_light_on, mode: execute, verify: light_switch, complement: bedroom_light_off,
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
              - {arm: right, x: 0.15, y: 0.0, z: -0.06, yaw: 180, time: 3.0}
              - {arm: right, x: 0.035, y: 0.0, z: -0.06, yaw: 180, time: 2.0}
              - {arm: right, x: 0.035, y: 0.0, z: 0.015, yaw: 180, time: 1.5}
              - {arm: right, x: 0.07, y: 0.0, z: 0.015, yaw: 180, time: 1.0}
              - {arm: right, x: 0.10, y: 0.0, z: 0.05, yaw: 180, time: 1.0}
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
