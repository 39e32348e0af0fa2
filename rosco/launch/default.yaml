# The default process set: `rosco launch default` (and docker/compose.yaml mirrors it).
#
# sim_bridge is the robot's hardware: without it nothing else means anything, so it is
# required (its exit stops the set). diagnostics answers `rosco ping`; it respawns rather
# than being required: a crash of a health-check server should be visible in `rosco ps`
# (restarts) and repaired, not take the rest of the set down with it. robot_state turns joint
# states and odometry into frames on tf; it respawns too.
name: default
shutdown_timeout: 5
processes:
  - name: sim_bridge
    module: sim_bridge
    # Its speed comes from $ROSCO_RTF (`rosco launch default --rtf max`), else 1x real time.
    required: true
  - name: robot_state
    module: services.robot_state
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: base
    module: services.base
    # The map as configuration, as map_server takes it: a map_server YAML (its PNG beside it),
    # here the default home's, named relative to the homes folder.
    args: ["--map", "default/map.yaml"]
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: arm
    module: services.arm
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: gripper
    module: services.gripper
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: perception
    module: services.perception
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: learner
    module: learning
    # The home's learner database: $ROSCO_HOME/learning/default/learner.sqlite.
    args: ["--home", "default"]
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: diagnostics
    module: services.diagnostics
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
  - name: executive
    module: executive
    respawn: true
    respawn_delay: 1.0
    max_respawns: 3
