# expect: field 'start': no 'start': name the state the machine begins in
format: 1
name: bad
states:
  wait: {block: sleep, transitions: {succeeded: succeeded, aborted: aborted}}
