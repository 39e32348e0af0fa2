# The default process set: `rosco launch default` (and docker/compose.yaml mirrors it).
#
# diagnostics answers `rosco ping`. It respawns rather than being required: a crash of a
# health-check server should be visible in `rosco ps` (restarts) and repaired, not take the
# rest of the set down with it.
name: default
shutdown_timeout: 5
processes:
  - name: diagnostics
    module: services.diagnostics
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
