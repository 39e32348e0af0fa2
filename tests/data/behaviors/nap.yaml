format: 1
name: nap
start: nap
states:
  nap: {block: sleep, params: {seconds: 0.1}, transitions: {succeeded: succeeded, aborted: aborted}}
