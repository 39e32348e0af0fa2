# Drop the object in the right gripper into a bin. The task frame is the centre of the bin's
# opening (deployment living_trash: the tag on the wall above the bin); the robot starts parked
# near it with the object in its right gripper and its arm out. Look at the bin, drive up to it
# (an arm out: a refined move, not navigate), bring the object over the opening, open the
# gripper, back the hand off, tuck. In the simulated home:
#   ROSCO_START_POSE=living_trash ROSCO_START_HOLDING=right:pill_box rosco run --deployment living_trash --launch default
format: 1
name: drop_in_trash
description: drop the object in the right gripper into the bin whose opening is at the task frame
outcomes: [succeeded, aborted]
start: look
states:
  look:
    block: look_at
    params: {frame: task_frame}
    transitions: {succeeded: approach, aborted: aborted}
  approach:
    # 62 cm from the bin's centre and 10 cm to its right: the bin stands in a corner, and the
    # usual stand (the right shoulder in line, 18 cm to its left) would put the base in the wall.
    block: navigate_refined
    params: {frame: task_frame, x: 0.62, y: 0.1, yaw: 180, timeout: 30}
    transitions: {succeeded: over_bin, aborted: aborted, timed_out: aborted}
  over_bin:
    # Up and over the rim, then 25 cm above the opening's centre, the gripper level.
    block: velocity_priority
    params:
      frame: task_frame
      waypoints:
        - {arm: right, x: 0.25, y: 0.0, z: 0.35, yaw: 180, time: 3.0}
        - {arm: right, x: 0.0, y: 0.0, z: 0.25, yaw: 180, time: 2.5}
    transitions: {succeeded: release, aborted: aborted}
  release:
    block: gripper
    params: {side: right, opening: 8.5, effort: 50}
    transitions: {succeeded: let_it_fall, aborted: aborted}
  let_it_fall:
    block: sleep
    params: {seconds: 1}
    transitions: {succeeded: back_off, aborted: aborted}
  back_off:
    block: velocity_priority
    params:
      frame: task_frame
      waypoints:
        - {arm: right, x: 0.25, y: 0.0, z: 0.35, yaw: 180, time: 2.0}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
