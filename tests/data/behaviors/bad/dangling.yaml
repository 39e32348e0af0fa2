# expect: state 'wait': field 'transitions.succeeded': outcome 'succeeded' goes to 'nap', which is neither a state nor an outcome of this machine
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: nap, aborted: aborted}}
