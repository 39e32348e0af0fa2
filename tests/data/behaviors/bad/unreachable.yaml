# expect: :7: state 'orphan': unreachable: no transition leads here from the start state 'wait'
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
  orphan: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
