# The stub of every manipulation behavior (thesis 3.2.2): situate the robot in front of the
# task frame. Start a new behavior from it with `rosco new my_behavior.yaml --from situate`.
# Task frames (see homes/default/deployments.yaml): origin at the point the
# behavior works on, x out of the mechanism toward the robot, z up.
format: 1
name: situate
description: tuck, drive to the task frame, refine, untuck the right arm, look at the task frame
outcomes: [succeeded, aborted]
start: tuck_arms
states:
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: drive_there, aborted: aborted}
  drive_there:
    block: navigate
    params: {frame: task_frame, x: 0.75, y: 0.0, yaw: 180}
    transitions: {succeeded: refine, aborted: aborted}
  refine:
    block: navigate_refined
    params: {frame: task_frame, x: 0.62, y: -0.18, yaw: 180, timeout: 30}
    transitions: {succeeded: untuck_right, aborted: aborted, timed_out: aborted}
  untuck_right:
    block: tuck
    params: {left: true, right: false}
    transitions: {succeeded: look, aborted: aborted}
  look:
    block: look_at
    params: {frame: task_frame}
    transitions: {succeeded: succeeded, aborted: aborted}
  # --- your steps go here: send look's succeeded to your first state (instead of to succeeded),
  # and your last state's succeeded to succeeded. A saved node runs as `library: NAME` (`rosco library list`).
