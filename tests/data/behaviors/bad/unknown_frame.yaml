# expect: state 'freeze': field 'params.source': unknown frame 'r_griper_tool_frame'; did you mean 'r_gripper_tool_frame'?
format: 1
name: bad
start: freeze
states:
  freeze: {block: freeze_frame, params: {source: r_griper_tool_frame}, transitions: {succeeded: succeeded, aborted: aborted}}
