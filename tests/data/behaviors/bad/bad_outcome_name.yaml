# expect: field 'transitions.timed_out': sleep has no outcome 'timed_out'
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted, timed_out: aborted}}
