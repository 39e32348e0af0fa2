# expect: :4: field 'start': the start state 'wiat' does not exist; did you mean 'wait'?
format: 1
name: bad
start: wiat
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
