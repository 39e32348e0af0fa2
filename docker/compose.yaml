# The default launch set (rosco/launch/default.yaml) as one container per process.
# tests/test_docker_compose.py keeps the two in step: same process names, same commands,
# a restart policy that mirrors respawn. Change both together.
#
#   docker compose -f docker/compose.yaml up --build
#
# Host networking: LCM multicast does not cross Docker bridge networks. ttl=1 lets the set
# span hosts on one LAN (run some services here, some on another machine).
name: rosco

x-rosco-service: &rosco-service
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: rosco-lcm:latest
  network_mode: host
  init: true  # reaps and signals what a process leaves behind, like the launcher does
  environment:
    LCM_DEFAULT_URL: "udpm://239.255.76.67:7667?ttl=1"
    PYTHONUNBUFFERED: "1"

services:
  sim_bridge:
    <<: *rosco-service
    command: ["python", "-m", "sim_bridge"]
    restart: "no"  # required: true; its exit stops the set
  robot_state:
    <<: *rosco-service
    command: ["python", "-m", "services.robot_state"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  base:
    <<: *rosco-service
    command: ["python", "-m", "services.base", "--map", "default/map.yaml"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  arm:
    <<: *rosco-service
    command: ["python", "-m", "services.arm"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  gripper:
    <<: *rosco-service
    command: ["python", "-m", "services.gripper"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  perception:
    <<: *rosco-service
    command: ["python", "-m", "services.perception"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  learner:
    <<: *rosco-service
    command: ["python", "-m", "learning", "--home", "default"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  diagnostics:
    <<: *rosco-service
    command: ["python", "-m", "services.diagnostics"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
  executive:
    <<: *rosco-service
    command: ["python", "-m", "executive"]
    restart: "on-failure:3"  # respawn: true, max_respawns: 3
