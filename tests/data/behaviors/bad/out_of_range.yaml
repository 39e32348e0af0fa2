# expect: :6: state 'wait': field 'params.seconds': must be between 0 and 3600 s, got -2
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, params: {seconds: -2}, transitions: {succeeded: succeeded, aborted: aborted}}
