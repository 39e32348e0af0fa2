# Push the chest's top drawer shut where the learner says (thesis chapter 6): the fingertips of
# the closed right gripper against the drawer's front, pushing it in, inside a `learning`
# container, with pulling it open (bedroom_drawers_pull.yaml) as its complement. Task frame:
# deployment bedroom_drawers_open, a point on the front of the top drawer as
# bedroom_drawers_pull.yaml leaves it (about 30 cm out), 15 cm left of the handle's centre
# (clear of the 18 cm bar) and 3 cm above it. The seed (its origin) must be on the open front:
# bedroom_drawers' origin, the handle with the drawer closed, lies inside the open drawer.
#
# drawer_push judges the try from two snapshots: the "before" one when the learner scans, the
# "after" one when the child has ended. Both fingertips must be pressing on something in both,
# and the hand must have moved at least 8 cm between them. So:
# - before the container the fingertips press on the front 7 cm below the seed (out of the
#   camera's way to it), with an effort too small to slide the drawer (it takes 8 N);
# - the child backs off, comes in at the learned point and pushes until the drawer is shut,
#   and goes on pressing on the shut front: it ends in contact, about 30 cm from "before";
# - a push that does not move the drawer ends about 7 cm from "before": a failure.
# After a failed try the hand is seldom in contact, so a retry is usually judged a failure too.
# Deploy: `rosco learn init behaviors/learning/bedroom_drawers_push.yaml --deployment bedroom_drawers_open`,
# and bedroom_drawers_pull.yaml --deployment bedroom_drawers (docs/learning.md).
format: 1
name: bedroom_drawers_push
description: push the open top drawer shut at the point the learner picks on its front
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: ../stubs/situate.yaml}
    transitions: {succeeded: lower_torso, aborted: aborted}
  lower_torso:
    block: spine
    params: {height: 0}
    transitions: {succeeded: make_finger, aborted: aborted}
  make_finger:
    block: gripper
    params: {side: right, opening: 0, effort: 40}
    transitions: {succeeded: hand_in_front, aborted: aborted}
  hand_in_front:
    # From the untucked pose (16 cm in front of the open front, beside the handle) to 20 cm in
    # front of the pressing point, level, the fingertips side by side.
    block: position_priority
    params: {side: right, frame: task_frame, x: 0.20, y: 0.0, z: -0.07, yaw: 180, speed: 0.05,
             angular_speed: 30, timeout: 20}
    transitions: {succeeded: stand_close, timed_out: stand_close, aborted: aborted}
  stand_close:
    # 52 cm from the open front: the hand reaches it, and 30 cm further, the front shut.
    block: navigate_refined
    params: {frame: task_frame, x: 0.52, y: -0.18, yaw: 180, timeout: 30}
    transitions: {succeeded: look, aborted: aborted, timed_out: aborted}
  look:
    block: look_at
    params: {frame: task_frame}
    transitions: {succeeded: touch, aborted: aborted}
  touch:
    # In to 8 cm past the front with little effort: the fingertips stop on it and stay pressed
    # there (the last waypoint is never reached).
    block: velocity_priority
    params:
      frame: task_frame
      max_effort: 2
      allow_skipped: 2
      waypoints:
        - {arm: right, x: 0.10, y: 0.0, z: -0.07, yaw: 180, time: 2.0}
        - {arm: right, x: -0.08, y: 0.0, z: -0.07, yaw: 180, time: 4.0}
    transitions: {succeeded: learned_push, aborted: learned_push}
  learned_push:
    block: learning
    params: {action: bedroom_drawers_push, mode: execute, verify: drawer_push, complement: bedroom_drawers_pull,
             side: right, offset: 0}
    machine:
      start: push
      outcomes: [succeeded, aborted]
      states:
        push:
          # Back off, up in front of the learned point, in, and on 40 cm past it: the drawer
          # shuts after about 30 cm and the fingertips go on pressing on its front (the last
          # waypoints are not reached).
          block: velocity_priority
          params:
            frame: task_frame
            max_effort: 20
            allow_skipped: 4
            waypoints:
              - {arm: right, x: 0.08, y: 0.0, z: -0.07, yaw: 180, time: 1.5}
              - {arm: right, x: 0.08, y: 0.0, z: 0.0, yaw: 180, time: 1.5}
              - {arm: right, x: 0.03, y: 0.0, z: 0.0, yaw: 180, time: 1.0}
              - {arm: right, x: -0.10, y: 0.0, z: 0.0, yaw: 180, time: 3.0}
              - {arm: right, x: -0.20, y: 0.0, z: 0.0, yaw: 180, time: 2.5}
              - {arm: right, x: -0.30, y: 0.0, z: 0.0, yaw: 180, time: 2.5}
              - {arm: right, x: -0.40, y: 0.0, z: 0.0, yaw: 180, time: 2.0}
          transitions: {succeeded: succeeded, aborted: succeeded}
    transitions: {succeeded: back_out, failed: back_out_after_failure, nothing_to_try: back_out, aborted: aborted}
  back_out:
    # Away from the shut front (the task frame is the deployment's again: the open front).
    block: velocity_priority
    params:
      frame: task_frame
      allow_skipped: 1
      waypoints:
        - {arm: right, x: 0.05, y: 0.0, z: 0.0, yaw: 180, time: 3.0}
    transitions: {succeeded: tuck_arms, aborted: tuck_arms}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
  back_out_after_failure:
    block: velocity_priority
    params:
      frame: task_frame
      allow_skipped: 1
      waypoints:
        - {arm: right, x: 0.15, y: 0.0, z: 0.0, yaw: 180, time: 3.0}
    transitions: {succeeded: tuck_arms_after_failure, aborted: tuck_arms_after_failure}
  tuck_arms_after_failure:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: aborted, aborted: aborted}
