# Push the chest's middle drawer shut where the learner says (thesis chapter 6): grasp its knob
# and push it in, inside a `learning` container, with pulling it open
# (bedroom_drawers_middle_pull.yaml) as its complement. Task frame: deployment
# bedroom_drawers_middle_open, the knob's grip point (the cap's centre) with the drawer as
# bedroom_drawers_middle_pull.yaml leaves it (about 29 cm out). The seed (its origin) must be on
# the open drawer: bedroom_drawers_middle's origin, the knob with the drawer closed, lies inside it.
#
# drawer_push judges the try from two snapshots: the "before" one when the learner scans, the
# "after" one when the child has ended. Both fingertips must be pressing on something in both,
# and the hand must have moved at least 8 cm between them. A grasp, not the fingertips against
# the front, for the reason given in bedroom_drawers_push.yaml (pressed on a surface, the stiff
# arm loads one fingertip and not the other). So:
# - before the container the gripper holds the cap, fingers one above the other (held from the
#   sides, the fingers side by side, only one fingertip pressed on it: 0 and 50 N; the upper
#   finger hides the cap's upper half from the camera, the lower half is in view);
# - the child lets go, backs off, grasps the knob at the learned point, pushes until the drawer
#   is shut and goes on pushing against it: it ends holding the cap, about 29 cm from "before";
# - a push that does not move the drawer ends where it began: a failure; a grasp that misses
#   ends with nothing between the fingers: a failure.
# A failed try leaves the gripper empty, so a retry starts out of contact and is judged a
# failure too: after a miss, run it again.
# Deploy: `rosco learn init behaviors/learning/bedroom_drawers_middle_push.yaml --deployment bedroom_drawers_middle_open`,
# and bedroom_drawers_middle_pull.yaml --deployment bedroom_drawers_middle (docs/learning.md).
format: 1
name: bedroom_drawers_middle_push
description: push the open middle drawer shut by its knob, grasped at the point the learner picks
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: ../stubs/situate.yaml}
    transitions: {succeeded: lower_torso, aborted: aborted}
  lower_torso:
    # The hand's joint pose below is for the torso down.
    block: spine
    params: {height: 0}
    transitions: {succeeded: narrow_gripper, aborted: aborted}
  narrow_gripper:
    block: gripper
    params: {side: right, opening: 2, effort: 30}
    transitions: {succeeded: hand_in_front, aborted: aborted}
  hand_in_front:
    # Joint space, from the untucked pose (16 cm in front of the knob, 22 cm right of it and 23 cm
    # above) to the hand level, fingers one above the other, 10 cm in front of the knob (52 cm
    # ahead of the base, about the nearest a level hand gets: the elbow at -124 of its -133 deg).
    # Differential IK stalls on the way from the untucked pose (the forearm would have to roll
    # past the wrist's limit); on this path the hand stays 9 cm or more off the drawer.
    block: joint_sequence
    params:
      key_frames:
        - {right: [-40.1, 49.8, -75.3, -124.1, -205.6, -68.8, -37.2], time: 5.0}
    transitions: {succeeded: open_gripper, aborted: aborted}
  open_gripper:
    # Wide open (9 cm) around the 4 cm cap: at 8 cm a fingertip caught on its rim once (pulling).
    block: gripper
    params: {side: right, opening: 9, effort: 50}
    transitions: {succeeded: stand_close, aborted: aborted}
  stand_close:
    # 56 cm from the open knob: the open fingers 1.5 cm off the cap, and the hand reaches
    # 29 cm further, to the drawer shut (85 cm ahead of the base).
    block: navigate_refined
    params: {frame: task_frame, x: 0.56, y: -0.18, yaw: 180, timeout: 30}
    transitions: {succeeded: look, aborted: aborted, timed_out: aborted}
  look:
    block: look_at
    params: {frame: task_frame}
    transitions: {succeeded: reach_knob, aborted: aborted}
  reach_knob:
    # Around the cap, at the seed: the knob is all there is to hold.
    block: position_priority
    params: {side: right, frame: task_frame, x: 0.0, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.03, timeout: 15}
    transitions: {succeeded: soften_knob, timed_out: soften_knob, aborted: aborted}
  soften_knob:
    # The arm goes soft where it is (a 3 N m cap on every joint) before the fingers close: a
    # stiff arm keeps the hand a few millimetres off the cap's centre, and the coupled fingers
    # then stop with one of them on it (59 N) and the other off (0 N); a soft one lets the
    # squeeze centre the hand, and both press.
    block: velocity_priority
    params:
      frame: task_frame
      max_effort: 3
      allow_skipped: 1
      waypoints:
        - {arm: right, x: 0.0, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 1.0}
    transitions: {succeeded: hold_knob, aborted: hold_knob}
  hold_knob:
    # On the cap the fingers may stop at its 4 cm before the gripper calls it a stall (the
    # block then aborts): close again; drawer_push judges whether the fingertips press on something.
    block: gripper
    params: {side: right, opening: 0, effort: 60}
    transitions: {succeeded: learned_push, aborted: hold_knob_again}
  hold_knob_again:
    # After that abort the gripper holds the gap it reached instead of squeezing (one fingertip
    # then read 58 N, the other 0): close again from there, which stalls at once and squeezes.
    block: gripper
    params: {side: right, opening: 0, effort: 60}
    transitions: {succeeded: learned_push, aborted: learned_push}
  learned_push:
    # offset -1 cm: the learned point lies on the cap's face (6 mm in front of its centre).
    block: learning
    params: {action: bedroom_drawers_middle_push, mode: execute, verify: drawer_push, complement: bedroom_drawers_middle_pull,
             side: right, offset: -1}
    machine:
      start: let_go_knob
      outcomes: [succeeded, aborted]
      states:
        let_go_knob:
          block: gripper
          params: {side: right, opening: 9, effort: 50}
          transitions: {succeeded: back_off_knob, aborted: aborted}
        back_off_knob:
          # Straight out off the cap, in front of the learned point.
          block: velocity_priority
          params:
            frame: task_frame
            waypoints:
              - {arm: right, x: 0.07, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 2.0}
          transitions: {succeeded: reach, aborted: reach}
        reach:
          block: position_priority
          params: {side: right, frame: task_frame, x: 0.0, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.03, timeout: 15}
          transitions: {succeeded: soften, timed_out: soften, aborted: aborted}
        soften:
          # As soften_knob: the squeeze centres the soft hand on the cap.
          block: velocity_priority
          params:
            frame: task_frame
            max_effort: 3
            allow_skipped: 1
            waypoints:
              - {arm: right, x: 0.0, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 1.0}
          transitions: {succeeded: grasp, aborted: grasp}
        grasp:
          block: gripper
          params: {side: right, opening: 0, effort: 60}
          transitions: {succeeded: hold_here, aborted: squeeze}
        squeeze:
          # After that abort the gripper holds the gap it reached instead of squeezing: close
          # again from there, which stalls on the object at once and keeps squeezing.
          block: gripper
          params: {side: right, opening: 0, effort: 60}
          transitions: {succeeded: hold_here, aborted: hold_here}
        hold_here:
          block: freeze_frame
          params: {source: r_gripper_tool_frame, parent: odom}
          transitions: {succeeded: push, aborted: aborted}
        push:
          # Along the tool's x, into the chest: the drawer shuts after about 29 cm and the hand
          # goes on pushing against it (the last waypoints are not reached).
          block: velocity_priority
          params:
            frame: hold_here
            max_effort: 20
            allow_skipped: 2
            waypoints:
              - {arm: right, x: 0.10, time: 1.5}
              - {arm: right, x: 0.20, time: 1.5}
              - {arm: right, x: 0.30, time: 1.5}
              - {arm: right, x: 0.36, time: 1.0}
          transitions: {succeeded: succeeded, aborted: succeeded}
    transitions: {succeeded: let_go, failed: let_go_after_failure, nothing_to_try: let_go, aborted: aborted}
  let_go:
    # Opening may stop short on the shut front (blocked at 5.4 cm of 6 once): the fingers are
    # clear of the handle by then, so go on.
    block: gripper
    params: {side: right, opening: 8, effort: 50}
    transitions: {succeeded: slide_off, aborted: slide_off}
  slide_off:
    # Straight back off the knob of the shut drawer (the task frame is the deployment's again:
    # the shut knob is 29 cm behind its origin).
    block: velocity_priority
    params:
      frame: task_frame
      allow_skipped: 1
      waypoints:
        - {arm: right, x: -0.20, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 2.0}
    transitions: {succeeded: back_off, aborted: back_off}
  back_off:
    block: navigate_refined
    params: {frame: base_footprint, x: -0.2, timeout: 15}
    transitions: {succeeded: tuck_arms, aborted: aborted, timed_out: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
  let_go_after_failure:
    block: gripper
    params: {side: right, opening: 8, effort: 50}
    transitions: {succeeded: back_off_after_failure, aborted: aborted}
  back_off_after_failure:
    block: navigate_refined
    params: {frame: base_footprint, x: -0.2, timeout: 15}
    transitions: {succeeded: tuck_arms_after_failure, aborted: aborted, timed_out: aborted}
  tuck_arms_after_failure:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: aborted, aborted: aborted}
