# expect: field 'format': 'format' must be 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
