# config/scripts/table_seq1.yaml — paper 000, sequence 1 (Fig. 11) for the script world.
# Legs A1, A2, then rotate, B1, B2; no leg is passed.
# The requests and results follow config/models/table_assembly.yaml exactly as
# daemon/model/table_test.cc drives it (TableDriver); delays are plausible
# durations of each recognition/manipulation (seconds of virtual time).
# Format: docs/scripts.md.
name: "paper 000, sequence 1 (Fig. 11)"
ordered: true
steps:
  - expect: perception.track_hands
    args: {"activity": "rotating"}
    after: 8.0
    note: "the user puts / rotates the tabletop; the hands stop"
  - expect: perception.estimate_tabletop
    after: 2.0
    result: {"grasp": true, "user_side": "A"}
    note: "tabletop pose estimated, grasp point found"
  - expect: motion.hold_tabletop
    args: {"hold": "far_side", "user_side": "A"}
    after: 4.0
    note: "the robot grasps and holds the tabletop"
  - expect: perception.count_legs
    after: 1.5
    result: {"far_leg": false}
    note: "legs counted on the work table"
  - expect: perception.watch_leg_pickup
    after: 3.0
    note: "the user picks up a leg"
  - expect: perception.locate_leg
    after: 2.0
    result: {"position": "A1"}
    note: "the hand carries the leg to its position"
  - expect: perception.track_hands
    args: {"activity": "attaching"}
    after: 20.0
    note: "the user screws the leg in; the hands stop"
  - expect: perception.verify_leg
    args: {"position": "A1"}
    after: 1.5
    result: {"attached": true}
    note: "the leg is attached"
  - expect: perception.count_legs
    after: 1.5
    result: {"far_leg": false}
    note: "legs counted on the work table"
  - expect: perception.watch_leg_pickup
    after: 3.0
    note: "the user picks up a leg"
  - expect: perception.locate_leg
    after: 2.0
    result: {"position": "A2"}
    note: "the hand carries the leg to its position"
  - expect: perception.track_hands
    args: {"activity": "attaching"}
    after: 20.0
    note: "the user screws the leg in; the hands stop"
  - expect: perception.verify_leg
    args: {"position": "A2"}
    after: 1.5
    result: {"attached": true}
    note: "the leg is attached"
  - expect: motion.release_tabletop
    after: 3.0
    note: "the robot releases the tabletop"
  - expect: perception.track_hands
    args: {"activity": "rotating"}
    after: 8.0
    note: "the user puts / rotates the tabletop; the hands stop"
  - expect: perception.estimate_tabletop
    after: 2.0
    result: {"grasp": true, "user_side": "B"}
    note: "tabletop pose estimated, grasp point found"
  - expect: motion.hold_tabletop
    args: {"hold": "far_side", "user_side": "B"}
    after: 4.0
    note: "the robot grasps and holds the tabletop"
  - expect: perception.count_legs
    after: 1.5
    result: {"far_leg": false}
    note: "legs counted on the work table"
  - expect: perception.watch_leg_pickup
    after: 3.0
    note: "the user picks up a leg"
  - expect: perception.locate_leg
    after: 2.0
    result: {"position": "B1"}
    note: "the hand carries the leg to its position"
  - expect: perception.track_hands
    args: {"activity": "attaching"}
    after: 20.0
    note: "the user screws the leg in; the hands stop"
  - expect: perception.verify_leg
    args: {"position": "B1"}
    after: 1.5
    result: {"attached": true}
    note: "the leg is attached"
  - expect: perception.count_legs
    after: 1.5
    result: {"far_leg": false}
    note: "legs counted on the work table"
  - expect: perception.watch_leg_pickup
    after: 3.0
    note: "the user picks up a leg"
  - expect: perception.locate_leg
    after: 2.0
    result: {"position": "B2"}
    note: "the hand carries the leg to its position"
  - expect: perception.track_hands
    args: {"activity": "attaching"}
    after: 20.0
    note: "the user screws the leg in; the hands stop"
  - expect: perception.verify_leg
    args: {"position": "B2"}
    after: 1.5
    result: {"attached": true}
    note: "the leg is attached"
  - expect: motion.release_tabletop
    after: 3.0
    note: "the robot releases the tabletop"
