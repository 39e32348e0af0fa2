# expect: :6: state 'sub': field 'params.file': no behavior file 'nowhere.yaml'
format: 1
name: bad
start: sub
states:
  sub: {block: state_machine, params: {file: nowhere.yaml}, transitions: {succeeded: succeeded, aborted: aborted}}
