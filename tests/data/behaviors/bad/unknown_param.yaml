# expect: state 'wait': field 'params.second': sleep has no parameter 'second'; did you mean 'seconds'?
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, params: {second: 2}, transitions: {succeeded: succeeded, aborted: aborted}}
