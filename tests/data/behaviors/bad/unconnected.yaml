# expect: state 'wait': field 'transitions.aborted': outcome 'aborted' is not connected
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: succeeded}}
