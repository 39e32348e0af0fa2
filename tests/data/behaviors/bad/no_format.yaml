# expect: :2: field 'format': is missing; give the version of the file format: 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
