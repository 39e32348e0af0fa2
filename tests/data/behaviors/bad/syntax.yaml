# expect: syntax.yaml:7: not valid YAML:
format: 1
name: bad
start: wait
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}
  other: [
