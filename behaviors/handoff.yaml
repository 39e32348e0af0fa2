# Hand an object to a person (thesis Figure 4). The task frame is the person's outstretched hand
# (deployment person: the tag on the couch's arm); the robot starts parked near them with the
# object in its right gripper and its arm out. Look where the person sits and find their face,
# say so, drive up to them, bring the object before their hand, hold it out to the hand and wait
# until the gripper feels them take it (the grip giving way as they tug), let go, draw the hand
# back, tuck. In the simulated home:
#   ROSCO_START_POSE=person ROSCO_START_HOLDING=right:pill_box rosco run --deployment person --launch default
format: 1
name: handoff
description: offer the object in the right gripper to the person whose hand is at the task frame
outcomes: [succeeded, aborted]
start: look_at_person
states:
  look_at_person:
    # Where a seated person's face is, from their outstretched hand.
    block: look_at
    params: {frame: task_frame, x: -0.5, y: 0.24, z: 0.33}
    transitions: {succeeded: find_face, aborted: aborted}
  find_face:
    block: detect_face
    params: {orientation_frame: base_footprint, timeout: 30}
    transitions: {succeeded: say, timed_out: aborted, aborted: aborted}
  say:
    block: speak
    params: {text: "here you are"}
    transitions: {succeeded: approach, aborted: aborted}
  approach:
    # 72 cm from the hand, right shoulder in line with it (an arm out: a refined move, not navigate).
    block: navigate_refined
    params: {frame: task_frame, x: 0.72, y: -0.18, yaw: 180, timeout: 30}
    transitions: {succeeded: before_hand, aborted: aborted, timed_out: aborted}
  before_hand:
    # The object level, about 14 cm short of the hand.
    block: joint_sequence
    params:
      key_frames:
        - {right: [-30.7, 29.6, -58.1, -119.6, 174.7, -78.3, -131.1], time: 4.0}
    transitions: {succeeded: wait_for_take, aborted: aborted}
  wait_for_take:
    # The person may take it while it is still moving toward their hand: wait around both.
    block: gripper_event
    params: {side: right, events: [slip]}
    machine:
      start: offer
      outcomes: [succeeded, aborted]
      states:
        offer:
          block: position_priority
          params: {side: right, frame: task_frame, x: 0.0, y: 0.0, z: 0.0, yaw: 180, speed: 0.04, timeout: 15}
          transitions: {succeeded: hold_out, timed_out: hold_out, aborted: aborted}
        hold_out:
          block: sleep
          params: {seconds: 20}
          transitions: {succeeded: succeeded, aborted: aborted}
    # Nobody took it (the wait ended): keep it rather than drop it.
    transitions: {detected_event: release, succeeded: aborted, aborted: aborted}
  release:
    # Wide open (short of the fingers' stops), clear of the object on both sides.
    block: gripper
    params: {side: right, opening: 8.5, effort: 50}
    transitions: {succeeded: withdraw, aborted: aborted}
  withdraw:
    # At once and briskly: the fingers are out of the way before the person draws it to their lap.
    block: position_priority
    params: {side: right, frame: r_gripper_tool_frame, x: -0.12, speed: 0.12, timeout: 10}
    transitions: {succeeded: tuck_arms, timed_out: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
