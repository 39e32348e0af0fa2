# The default home: four rooms on a 9 m x 8 m floor (x east, y north, metres, yaw in degrees).
#
#   y=8 +-------------------+---------------+
#       |  bedroom          |  closet       |
#       |  (chest of        |  (behind the  |
#       |   drawers)        |   locked door)|
#   y=4 +------   ----------+-----  ====----+   ==== locked door, push button beside it
#       |  living room      |  kitchen      |
#       |  (couch, person,  |  (fridge)     |
#       |   table, trash)       doorway     |
#   y=0 +-------------------+---------------+
#      x=0                 x=5             x=9
#
# Mechanisms are in the included files; each has an ArUco tag attached beside it.
format: 1
name: default
floor: {size: [9.0, 8.0], center: [4.5, 4.0]}
rooms:
  - {name: living_room, bounds: [0.0, 0.0, 5.0, 4.0]}
  - {name: kitchen, bounds: [5.0, 0.0, 9.0, 4.0]}
  - {name: bedroom, bounds: [0.0, 4.0, 5.0, 8.0]}
  - {name: closet, bounds: [5.0, 4.0, 9.0, 8.0]}
walls:
  # outer walls
  - {from: [0.0, 0.0], to: [9.0, 0.0]}
  - {from: [9.0, 0.0], to: [9.0, 8.0]}
  - {from: [9.0, 8.0], to: [0.0, 8.0]}
  - {from: [0.0, 8.0], to: [0.0, 0.0]}
  # living room | kitchen, doorway y 1.4 .. 2.6
  - {from: [5.0, 0.0], to: [5.0, 1.4]}
  - {from: [5.0, 2.6], to: [5.0, 4.0]}
  # living room | bedroom, doorway x 1.9 .. 3.1
  - {from: [0.0, 4.0], to: [1.9, 4.0]}
  - {from: [3.1, 4.0], to: [5.0, 4.0]}
  # kitchen | closet: the locked door fills x 6.9 .. 7.9
  - {from: [5.0, 4.0], to: [6.9, 4.0]}
  - {from: [7.9, 4.0], to: [9.0, 4.0]}
  # bedroom | closet
  - {from: [5.0, 4.0], to: [5.0, 8.0]}
include:
  - mechanisms.yaml
  - people.yaml
