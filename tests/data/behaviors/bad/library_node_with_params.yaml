# expect: :8: state 'grasp': field 'params': a library node runs its entry as saved: give 'library' and 'transitions' only
format: 1
name: bad
start: grasp
states:
  grasp:
    library: careful_grasp
    params: {side: left}
    transitions: {succeeded: succeeded, aborted: aborted}
