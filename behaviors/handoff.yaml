# Hand an object to a person (thesis Figure 4): find their face, offer the held object toward
# them, wait (around a sleep) until the gripper feels them take it, let go, tuck.
format: 1
name: handoff
description: offer the object in the right gripper to the person in front of the robot
outcomes: [succeeded, aborted]
start: find_face
states:
  find_face:
    block: detect_face
    params: {orientation_frame: base_footprint, timeout: 30}
    transitions: {succeeded: say, timed_out: aborted, aborted: aborted}
  say:
    block: speak
    params: {text: "here you are"}
    transitions: {succeeded: offer, aborted: aborted}
  offer:
    block: joint_sequence
    params:
      key_frames:
        - {right: [-20, 20, -30, -80, 0, -30, 0], time: 3.0}
    transitions: {succeeded: wait_for_take, aborted: aborted}
  wait_for_take:
    block: gripper_event
    params: {side: right, events: [bump, slip]}
    machine:
      start: wait
      outcomes: [succeeded, aborted]
      states:
        wait:
          block: sleep
          params: {seconds: 20}
          transitions: {succeeded: succeeded, aborted: aborted}
    transitions: {detected_event: release, succeeded: release, aborted: aborted}
  release:
    block: gripper
    params: {side: right, opening: 8, effort: 50}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
