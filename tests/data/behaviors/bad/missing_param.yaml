# expect: state 'sub': field 'params.file': state_machine needs 'file'
format: 1
name: bad
start: sub
states:
  sub: {block: state_machine, transitions: {succeeded: succeeded, aborted: aborted}}
