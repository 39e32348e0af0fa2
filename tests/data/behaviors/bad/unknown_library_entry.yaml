# expect: :6: state 'grasp': field 'library': no library entry 'careful_grasp' (`rosco library list` shows the entries)
format: 1
name: bad
start: grasp
states:
  grasp: {library: careful_grasp, transitions: {succeeded: succeeded, aborted: aborted}}
