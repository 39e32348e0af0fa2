# expect: state 'look': field 'block': unknown block 'slep'; did you mean 'sleep'?
format: 1
name: bad
start: look
states:
  look: {block: slep, transitions: {succeeded: succeeded, aborted: aborted}}
