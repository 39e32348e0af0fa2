# The default home's deployments: one behavior per mechanism, in a task frame given as an offset
# from the ArUco tag beside it (thesis §2.3). `rosco deploy` imports this file into the home's store
# on first use (or with `rosco deploy import`); the store, not this file, is what runs and what
# `rosco deploy adjust` changes.
#
# Every task frame: origin at the point the behavior works on, x out of the mechanism toward where
# the robot stands, z up. Offsets are in the tag's frame (x right, y up, z out of the tag): xyz in
# metres, rpy_deg roll/pitch/yaw about the tag's fixed x, y, z axes. tag_pose is where perception
# saw the tag on the map (`rosco where --json` from the deployment's parking pose in site.yaml): it
# tells `rosco deploy adjust` which way is up at the tag. The behavior files are written with the
# executive; until then `rosco deploy list` marks them missing.
format: 1
home: default
deployments:
  - name: bedroom_drawers
    behavior: behaviors/open_drawer.yaml
    tag: 0
    offset: {xyz: [0, -0.34, 0.518], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [2.5, 7.939, 1.25], rpy_deg: [90, 0, 0]}
    note: "top drawer: the bar handle's grip point, drawer closed"
  - name: bedroom_drawers_open
    behavior: behaviors/learning/bedroom_drawers_push.yaml
    tag: 0
    offset: {xyz: [-0.03, -0.34, 0.808], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [2.5, 7.939, 1.25], rpy_deg: [90, 0, 0]}
    note: "top drawer pulled 29 cm out (as bedroom_drawers_pull leaves it): the bar handle's grip point, 3 cm left of its centre"
  - name: bedroom_drawers_middle
    behavior: behaviors/learning/bedroom_drawers_middle_pull.yaml
    tag: 0
    offset: {xyz: [0, -0.584, 0.509], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [2.5, 7.939, 1.25], rpy_deg: [90, 0, 0]}
    note: "middle drawer: the knob's grip point (the centre of its cap), drawer closed"
  - name: bedroom_drawers_middle_open
    behavior: behaviors/learning/bedroom_drawers_middle_push.yaml
    tag: 0
    offset: {xyz: [0, -0.584, 0.799], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [2.5, 7.939, 1.25], rpy_deg: [90, 0, 0]}
    note: "middle drawer pulled 29 cm out (as bedroom_drawers_middle_pull leaves it): the knob's grip point"
  - name: bedroom_light
    behavior: behaviors/light_switch.yaml
    tag: 3
    offset: {xyz: [0.13, -0.1, -0.002], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [3.53, 4.052, 1.25], rpy_deg: [90, 0, 180]}
    note: "paddle switch: centre of the plate on the wall"
  - name: living_light
    behavior: behaviors/light_switch.yaml
    tag: 1
    offset: {xyz: [-0.13, -0.1, -0.002], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [4.946, 0.969, 1.25], rpy_deg: [90, 0, -90]}
    note: "the thesis' 0.8 cm toggle: centre of the plate on the wall"
  - name: living_rocker
    behavior: behaviors/rocker_switch.yaml
    tag: 4
    offset: {xyz: [0.13, -0.1, -0.002], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [4.946, 3.029, 1.25], rpy_deg: [90, 0, -90]}
    note: "decora rocker (the living room's floor lamp): centre of the plate on the wall"
  - name: living_table
    behavior: behaviors/pick_up_pill_box.yaml
    tag: 9
    offset: {xyz: [0.25, -0.199, 0.468], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [1.396, 0.053, 0.991], rpy_deg: [90, 0, 180]}
    note: "the pill box where it starts on the table"
  - name: living_trash
    behavior: behaviors/drop_in_trash.yaml
    tag: 10
    offset: {xyz: [0, -0.6, 0.228], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [4.942, 3.699, 1], rpy_deg: [90, 0, -90]}
    note: "centre of the bin's opening"
  - name: kitchen_light
    behavior: behaviors/light_switch.yaml
    tag: 2
    offset: {xyz: [-0.13, -0.1, -0.002], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [5.052, 3.029, 1.25], rpy_deg: [90, 0, 90]}
    note: "big toggle: centre of the plate on the wall"
  - name: fridge
    behavior: behaviors/open_fridge.yaml
    tag: 6
    offset: {xyz: [-0.18, -0.2, 0.753], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [8.95, 1.129, 1.3], rpy_deg: [90, 0, -90]}
    note: "the door handle's grip point, door closed"
  - name: closet_door
    behavior: behaviors/push_door_open.yaml
    tag: 7
    offset: {xyz: [0.96, -0.3, 0.018], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [6.776, 3.946, 1.3], rpy_deg: [90, 0, 0]}
    note: "the kitchen-side lever handle; x toward the kitchen"
  - name: closet_button
    behavior: behaviors/press_button.yaml
    tag: 8
    offset: {xyz: [-0.15, -0.15, 0.024], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [8.45, 3.946, 1.25], rpy_deg: [90, -0.1, 0]}
    note: "the button's face (unlocks the closet door)"
  - name: closet_rocker
    behavior: behaviors/rocker_switch.yaml
    tag: 5
    offset: {xyz: [0.13, -0.1, -0.002], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [6.321, 3.946, 1.25], rpy_deg: [90, -0.1, 0]}
    note: "mini rocker (the kitchen's counter lamp): centre of the plate on the wall"
  - name: person
    behavior: behaviors/handoff.yaml
    tag: 20
    offset: {xyz: [-1.1, 0.44, 0.148], rpy_deg: [-90, -90, 0]}
    tag_pose: {xyz: [0.858, 2.76, 0.36], rpy_deg: [90, 0, 90]}
    note: "the seated person's outstretched right hand"
