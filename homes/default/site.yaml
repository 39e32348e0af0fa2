# The default home as the robot serves it: its rooms, where it may be parked and where it may start.
# (The map beside this file is made from the simulated home by `python -m sim_bridge.build_map`;
# the deployments seed is deployments.yaml.) x east, y north, metres; yaw in degrees.
format: 1
name: default
# The floor plan: which part of the map is which room (`rosco where` names the room the robot is in).
rooms:
  living_room: [0.0, 0.0, 5.0, 4.0]
  kitchen: [5.0, 0.0, 9.0, 4.0]
  bedroom: [0.0, 4.0, 5.0, 8.0]
  closet: [5.0, 4.0, 9.0, 8.0]
# Where the robot may start (random start poses are drawn inside these, facing anywhere).
robot_start:
  default: {xyz: [2.5, 2.0, 0.0], rpy_deg: [0, 0, 0]}
  # Named places to start at (`--start-pose NAME`): about a metre and a half in front of a
  # deployment's mechanism, facing it, with its tag in the head camera's view (the way a user
  # parks the robot before running a behavior there). Named like the deployments.
  poses:
    living_light: {xyz: [2.5, 2.0, 0.0], rpy_deg: [0, 0, 0]}
    living_rocker: {xyz: [3.4, 2.9, 0.0], rpy_deg: [0, 0, 0]}
    bedroom_drawers: {xyz: [2.5, 6.2, 0.0], rpy_deg: [0, 0, 90]}
    bedroom_drawers_open: {xyz: [2.5, 6.2, 0.0], rpy_deg: [0, 0, 90]}
    bedroom_drawers_middle: {xyz: [2.5, 6.2, 0.0], rpy_deg: [0, 0, 90]}
    bedroom_drawers_middle_open: {xyz: [2.5, 6.2, 0.0], rpy_deg: [0, 0, 90]}
    # Within the right arm's reach of the chest (tests): the top handle 0.73 m ahead, in front of
    # the right shoulder, still in reach with the drawer 20 cm open.
    bedroom_drawers_reach: {xyz: [2.31, 6.7, 0.0], rpy_deg: [0, 0, 90]}
    bedroom_light: {xyz: [3.4, 5.6, 0.0], rpy_deg: [0, 0, -90]}
    kitchen_light: {xyz: [6.6, 2.9, 0.0], rpy_deg: [0, 0, 180]}
    closet_rocker: {xyz: [6.45, 2.6, 0.0], rpy_deg: [0, 0, 90]}
    closet_button: {xyz: [8.2, 2.7, 0.0], rpy_deg: [0, 0, 90]}
    living_trash: {xyz: [3.7, 3.4, 0.0], rpy_deg: [0, 0, 0]}
    living_table: {xyz: [1.4, 1.6, 0.0], rpy_deg: [0, 0, -90]}
    fridge: {xyz: [7.4, 1.2, 0.0], rpy_deg: [0, 0, 0]}
    closet_door: {xyz: [6.8, 2.5, 0.0], rpy_deg: [0, 0, 90]}
    # The person's tag is low on the couch's arm: the head is turned down to it (head_deg: pan,
    # tilt; positive tilt looks down), as a user parking the robot would point it.
    person: {xyz: [2.3, 1.9, 0.0], rpy_deg: [0, 0, 180], head_deg: [-31, 26]}
  regions:
    living_room: [1.5, 0.8, 4.2, 3.2]
    kitchen: [5.8, 0.8, 8.2, 3.2]
    bedroom: [0.8, 4.8, 4.2, 7.2]
