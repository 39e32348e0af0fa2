# expect: field 'start': is missing; give the name of the state the machine begins in
format: 1
name: bad
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
