# expect: field 'params.file': 'self_include.yaml' includes itself
format: 1
name: bad
start: sub
states:
  sub: {block: state_machine, params: {file: self_include.yaml}, transitions: {succeeded: succeeded, aborted: aborted}}
