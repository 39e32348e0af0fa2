# Pull the chest's top drawer open by its bar handle where the learner says (thesis chapter 6):
# open_drawer.yaml's grasp-and-pull inside a `learning` container, with pushing it shut
# (bedroom_drawers_push.yaml) as its complement. Task frame: the bar handle's grip point with
# the drawer closed (deployment bedroom_drawers).
#
# drawer_pull judges the try from two snapshots: the "before" one when the learner scans (the
# hand where the states before the container left it) and the "after" one when the child has
# ended. It asks that the gripper still holds something (gap > 4 mm) and that the hand is at
# least 10 cm from where it was. So:
# - before the container the hand waits 7 cm in front of the handle, level, its fingers one
#   above the other and nearly closed (they would hide the bar from the camera open); a grasp
#   that holds the bar but does not bring the drawer out leaves it 7 cm from there: a failure;
# - the child ends holding the handle, the drawer 28 cm out (about 21 cm from "before");
# - a hand that closed on nothing would be pulled back through the air to the same place as a
#   hand holding the drawer, so the child then lowers it 15 cm, which a held drawer does not let
#   it do: a retry starts from there, 15 cm from where a good pull ends.
# The gripper lets go only after the container, so the "after" snapshot sees it closed on the bar.
# Deploy: `rosco learn init behaviors/learning/bedroom_drawers_pull.yaml --deployment bedroom_drawers`,
# and bedroom_drawers_push.yaml --deployment bedroom_drawers_open (docs/learning.md).
format: 1
name: bedroom_drawers_pull
description: pull the top drawer open by its bar handle at the point the learner picks
outcomes: [succeeded, aborted]
start: situate
states:
  situate:
    block: state_machine
    params: {file: ../stubs/situate.yaml}
    transitions: {succeeded: stand_back, aborted: aborted}
  stand_back:
    # 82 cm from the handle (open_drawer.yaml): the arm reaches the handle and still pulls 28 cm.
    block: navigate_refined
    params: {frame: task_frame, x: 0.82, y: -0.18, yaw: 180, timeout: 30}
    transitions: {succeeded: lower_torso, aborted: aborted, timed_out: aborted}
  lower_torso:
    # The pregrasp's joint angles put the hand at the handle's height with the torso down.
    block: spine
    params: {height: 0}
    transitions: {succeeded: narrow_gripper, aborted: aborted}
  narrow_gripper:
    block: gripper
    params: {side: right, opening: 2, effort: 30}
    transitions: {succeeded: pregrasp, aborted: aborted}
  pregrasp:
    # The hand level, fingers one above the other, about 14 cm in front of the handle.
    block: joint_sequence
    params:
      key_frames:
        - {right: [-27.2, 10.1, -54.4, -97.5, -171.5, -69.8, -39.0], time: 4.0}
    transitions: {succeeded: wait_in_front, aborted: aborted}
  wait_in_front:
    block: position_priority
    params: {side: right, frame: task_frame, x: 0.07, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.05, timeout: 15}
    transitions: {succeeded: learned_pull, timed_out: learned_pull, aborted: aborted}
  learned_pull:
    # offset -1 cm: the learned point lies on the bar's surface (7 mm radius): reach for its axis.
    block: learning
    params: {action: bedroom_drawers_pull, mode: execute, verify: drawer_pull, complement: bedroom_drawers_push,
             side: right, offset: -1}
    machine:
      start: open_gripper
      outcomes: [succeeded, aborted]
      states:
        open_gripper:
          block: gripper
          params: {side: right, opening: 8, effort: 50}
          transitions: {succeeded: approach, aborted: aborted}
        approach:
          block: position_priority
          params: {side: right, frame: task_frame, x: 0.07, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.05, timeout: 15}
          transitions: {succeeded: reach, timed_out: reach, aborted: aborted}
        reach:
          # Straight in around the bar; if the fingertips touch the front first, grasp from there.
          block: position_priority
          params: {side: right, frame: task_frame, x: 0.0, y: 0.0, z: 0.0, roll: 90, yaw: 180, speed: 0.03, timeout: 15}
          transitions: {succeeded: grasp, timed_out: grasp, aborted: aborted}
        grasp:
          # On the bar the fingers may stop at its 1.4 cm before the gripper calls it a stall
          # (the block then aborts): close again, then pull; drawer_pull judges whether the bar was held.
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
          transitions: {succeeded: pull, aborted: aborted}
        pull:
          block: velocity_priority
          params:
            frame: hold_here
            max_effort: 20
            waypoints:
              - {arm: right, x: -0.10, time: 1.5}
              - {arm: right, x: -0.20, time: 1.5}
              - {arm: right, x: -0.28, time: 1.5}
          transitions: {succeeded: lower_if_free, aborted: lower_if_free}
        lower_if_free:
          # hold_here's -y is down (the tool frame rolled 90 deg). A held drawer stops the hand
          # where it is (the waypoint is skipped); an empty hand goes down 15 cm. Gently: at
          # 8 N m the wrist gave 14 deg pressing on the bar, and the tilted fingers then dragged
          # the drawer out to its stop as the base backed away.
          block: velocity_priority
          params:
            frame: hold_here
            max_effort: 3
            allow_skipped: 1
            waypoints:
              - {arm: right, x: -0.28, y: -0.15, time: 2.0}
          transitions: {succeeded: succeeded, aborted: succeeded}
    transitions: {succeeded: let_go, failed: let_go_after_failure, nothing_to_try: let_go, aborted: aborted}
  let_go:
    # Open enough to clear the bar (1.4 cm), not so far that a fingertip drags on the front.
    # Should the fingers stop short while opening, they are clear of the handle by then: go on.
    block: gripper
    params: {side: right, opening: 6, effort: 50}
    transitions: {succeeded: slide_off, aborted: slide_off}
  slide_off:
    # Level again and a little back along the bar (the drawer about 29 cm out; a level hand
    # gets no nearer the base than about 50 cm), so the open fingers slide off it straight as
    # the base backs away.
    block: velocity_priority
    params:
      frame: task_frame
      allow_skipped: 1
      waypoints:
        - {arm: right, x: 0.32, y: 0.0, z: 0.0, roll: 90, yaw: 180, time: 2.0}
    transitions: {succeeded: back_off, aborted: back_off}
  back_off:
    # The arm is near the inner edge of its reach: back the base away to slide the open
    # fingers off the handle.
    block: navigate_refined
    params: {frame: base_footprint, x: -0.2, timeout: 15}
    transitions: {succeeded: tuck_arms, aborted: aborted, timed_out: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
  let_go_after_failure:
    block: gripper
    params: {side: right, opening: 6, effort: 50}
    transitions: {succeeded: back_off_after_failure, aborted: aborted}
  back_off_after_failure:
    block: navigate_refined
    params: {frame: base_footprint, x: -0.2, timeout: 15}
    transitions: {succeeded: tuck_arms_after_failure, aborted: aborted, timed_out: aborted}
  tuck_arms_after_failure:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: aborted, aborted: aborted}
