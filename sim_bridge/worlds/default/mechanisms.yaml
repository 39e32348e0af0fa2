# The default home's mechanisms and furniture (the people are in people.yaml).
#
# Poses are in the world frame: xyz in metres, rpy in degrees. Every mechanism's local +x points
# out of its front (or out of the wall it is mounted on) toward where the robot stands; a wall
# surface is 0.05 m from the wall's line. Wall-mounted things have their pose on that surface.
# Robot stand-off poses (base centre, ~0.6 m in front) are in the comments.
#
# Each mechanism has an ArUco tag beside it: a flat square whose +z faces out of the surface,
# 0.10 m, ids 0..10. Its pose is relative to the mechanism. rpy_deg [90, 0, 90] turns the tag's
# +z onto the mechanism's +x (out) and its +y onto up; it sits 2 mm in front of its surface.
mechanisms:
  # --- bedroom ----------------------------------------------------------------------------
  - name: bedroom_drawers            # against the north wall, facing -y; robot at (2.5, 6.8)
    kind: chest_of_drawers
    pose: {xyz: [2.5, 7.72, 0.0], rpy_deg: [0, 0, -90]}
    params:
      size_m: [0.45, 0.80, 1.05]     # depth, width, height
      plinth_m: 0.30
      travel_m: 0.35
      friction_n: 8.0
      drawers:                       # top to bottom; grip heights 0.91, 0.66, 0.53 m
        - {name: top, handle: bar}
        - {name: middle, handle: knob}
        - {name: bottom, handle: lip}
    attached:                      # on the wall above the chest
      - {kind: aruco_tag, pose: {xyz: [-0.228, 0.0, 1.25], rpy_deg: [90, 0, 90]}, params: {id: 0, size_m: 0.10}}

  - name: bedroom_light              # wall y = 4, east of the doorway, facing +y; robot at (3.4, 4.65)
    kind: light_switch
    pose: {xyz: [3.4, 4.05, 1.15], rpy_deg: [0, 0, 90]}
    params: {style: paddle, controls: bedroom}
    attached:
      - {kind: aruco_tag, pose: {xyz: [0.002, -0.13, 0.10], rpy_deg: [90, 0, 90]}, params: {id: 3, size_m: 0.10}}

  # --- living room ------------------------------------------------------------------------
  - name: living_light               # wall x = 5, south of the kitchen doorway, facing -x; robot at (4.35, 1.1)
    kind: light_switch
    pose: {xyz: [4.95, 1.1, 1.15], rpy_deg: [0, 0, 180]}
    params: {style: toggle, controls: living_room}    # the thesis' 0.8 cm lever
    attached:
      - {kind: aruco_tag, pose: {xyz: [0.002, 0.13, 0.10], rpy_deg: [90, 0, 90]}, params: {id: 1, size_m: 0.10}}

  - name: living_rocker              # wall x = 5, north of the kitchen doorway, facing -x; robot at (4.35, 2.9)
    kind: rocker_switch
    pose: {xyz: [4.95, 2.9, 1.15], rpy_deg: [0, 0, 180]}
    params: {style: decora, controls: living_room, lamp: floor_lamp}     # the floor lamp, off at the start
    attached:
      - {kind: aruco_tag, pose: {xyz: [0.002, -0.13, 0.10], rpy_deg: [90, 0, 90]}, params: {id: 4, size_m: 0.10}}

  - name: living_table               # against the south wall, facing +y; robot at (1.4, 1.25)
    kind: table
    pose: {xyz: [1.4, 0.42, 0.0], rpy_deg: [0, 0, 90]}
    params: {size_m: [0.60, 1.00, 0.74]}
    attached:
      - name: pill_box               # the object to hand to the person
        kind: graspable
        pose: {xyz: [0.10, 0.25, 0.74]}
        params: {shape: box, width_m: 0.06, height_m: 0.12, mass_kg: 0.2, friction: 1.0}
      - {kind: aruco_tag, pose: {xyz: [-0.368, 0.0, 1.00], rpy_deg: [90, 0, 90]}, params: {id: 9, size_m: 0.10}}

  - name: living_trash               # north-east corner, facing -x; robot at (4.1, 3.55)
    kind: trash_can
    pose: {xyz: [4.72, 3.7, 0.0], rpy_deg: [0, 0, 180]}
    params: {radius_m: 0.16, height_m: 0.40}
    attached:
      - {kind: aruco_tag, pose: {xyz: [-0.228, 0.0, 1.00], rpy_deg: [90, 0, 90]}, params: {id: 10, size_m: 0.10}}

  # --- kitchen ----------------------------------------------------------------------------
  - name: kitchen_light              # wall x = 5, north of the doorway, facing +x; robot at (5.65, 2.9)
    kind: light_switch
    pose: {xyz: [5.05, 2.9, 1.15], rpy_deg: [0, 0, 0]}
    params: {style: big_toggle, controls: kitchen}
    attached:
      - {kind: aruco_tag, pose: {xyz: [0.002, 0.13, 0.10], rpy_deg: [90, 0, 90]}, params: {id: 2, size_m: 0.10}}

  - name: fridge                     # against the east wall, facing -x, hinge on the north edge; robot at (7.6, 1.3)
    kind: refrigerator
    pose: {xyz: [8.62, 1.6, 0.0], rpy_deg: [0, 0, 180]}
    params:
      size_m: [0.65, 0.70, 1.75]
      latch_force_n: 40.0            # at the handle, perpendicular to the door
      latch_angle_rad: 0.087
      hinge_friction_nm: 1.0
    attached:                      # on the east wall, south of the fridge
      - {kind: aruco_tag, pose: {xyz: [-0.328, 0.47, 1.30], rpy_deg: [90, 0, 90]}, params: {id: 6, size_m: 0.10}}

  - name: closet_door                # fills the wall gap x 6.95 .. 7.85 at y = 4; swings into the closet
    kind: locked_door                # robot at (7.4, 3.35), pushing toward +y
    pose: {xyz: [6.975, 4.0, 0.0], rpy_deg: [0, 0, 0]}
    params: {size_m: [0.86, 2.0], mass_kg: 15.0, hinge_friction_nm: 1.0}
    attached:                      # on the wall west of the door, kitchen side (its +z faces -y)
      - {kind: aruco_tag, pose: {xyz: [-0.20, -0.052, 1.30], rpy_deg: [90, 0, 0]}, params: {id: 7, size_m: 0.10}}

  - name: closet_button              # wall y = 4 east of the door, facing -y; robot at (8.3, 3.35)
    kind: push_button
    pose: {xyz: [8.3, 3.95, 1.1], rpy_deg: [0, 0, -90]}
    params: {unlocks: closet_door, travel_m: 0.008, spring_force_n: 4.0}
    attached:
      - {kind: aruco_tag, pose: {xyz: [0.002, 0.15, 0.15], rpy_deg: [90, 0, 90]}, params: {id: 8, size_m: 0.10}}

  - name: closet_rocker              # wall y = 4 west of the closet door, facing -y: the kitchen's counter lamp; robot at (6.45, 3.35)
    kind: rocker_switch
    pose: {xyz: [6.45, 3.95, 1.15], rpy_deg: [0, 0, -90]}
    params: {style: mini, controls: kitchen, lamp: counter_lamp}
    attached:
      - {kind: aruco_tag, pose: {xyz: [0.002, -0.13, 0.10], rpy_deg: [90, 0, 90]}, params: {id: 5, size_m: 0.10}}
