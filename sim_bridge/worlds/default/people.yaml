# The living room's couch, against the west wall and facing east into the room, with a person
# seated at its centre whose right hand is held out at 0.8 m (world [1.01, 1.66, 0.80]): a
# robot standing ~0.8 m in front of the hand, at ~[1.8, 1.66] facing west, can hand them
# something. The couch occupies x 0.06..0.86, y 0.95..2.85 (the person's feet reach x 1.1).
mechanisms:
  - name: person
    kind: seated_person
    pose: {xyz: [0.46, 1.9, 0.0], rpy_deg: [0, 0, 0]}
    params: {length_m: 1.9}
    attached:
      # On the front of the couch's left (north) arm, facing into the room (couch frame).
      - name: person_tag
        kind: aruco_tag
        pose: {xyz: [0.402, 0.86, 0.36], rpy_deg: [90, 0, 90]}
        params: {id: 20, size_m: 0.10}
