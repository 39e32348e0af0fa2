# The training tutorial's first behavior: wave the right arm and say hello.
format: 1
name: wave_hello
description: wave and say hello
outcomes: [succeeded, aborted]
start: hello
states:
  hello:
    block: speak
    params: {text: "hello, I am a PR2"}
    transitions: {succeeded: untuck, aborted: aborted}
  untuck:
    block: tuck
    params: {left: true, right: false}
    transitions: {succeeded: wave, aborted: aborted}
  wave:
    block: joint_sequence
    params:
      key_frames:
        - {right: [-30, -20, -90, -90, 0, -20, 0], time: 2.0}
        - {right: [-60, -20, -90, -60, 0, -20, 0], time: 0.8}
        - {right: [-30, -20, -90, -90, 0, -20, 0], time: 0.8}
        - {right: [-60, -20, -90, -60, 0, -20, 0], time: 0.8}
        - {right: [-30, -20, -90, -90, 0, -20, 0], time: 0.8}
    transitions: {succeeded: tuck_arms, aborted: aborted}
  tuck_arms:
    block: tuck
    params: {left: true, right: true}
    transitions: {succeeded: succeeded, aborted: aborted}
