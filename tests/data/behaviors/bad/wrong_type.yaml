# expect: field 'params.seconds': must be a number in s, got 'three'
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, params: {seconds: three}, transitions: {succeeded: succeeded, aborted: aborted}}
