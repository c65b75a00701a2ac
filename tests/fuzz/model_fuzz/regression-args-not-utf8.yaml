# config/models/table_assembly.yaml — paper 000's small-table assembly with a HIRO-like
# robot, as a Mealy machine (Figs. 4-7, Sec. II-D) in the format of docs/task-models.md.
#
# The tabletop has four leg positions on two sides: side A = {A1, A2}, side B = {B1, B2}.
# One side faces the user (user_side, reported by the tabletop-pose estimation); the robot
# holds the other one. A leg the user starts at a position of the held side gets a rotate
# request: the robot releases, the user rotates, the robot holds again — so every one of
# the 24 leg orders can be completed. Counts and the choices made: docs/task-models.md.
version: 1
model: table_assembly
doc: "Small-table assembly, Ueda/Miura et al. (paper 000): 4 legs, 2 sides, HIRO holds the far side."

domains:
  position: [A1, A2, B1, B2]
  side: [A, B]

descriptors:
  # Fig. 4 (a)-(f)
  attached: {type: set, of: position, initial: [], doc: "(a) which legs are attached (count = count(attached))"}
  robot_holds: {type: bool, initial: false, doc: "(b) the robot holds the tabletop"}
  user_holds: {type: bool, initial: false, doc: "(c) the user holds the tabletop"}
  user_attaching: {type: bool, initial: false, doc: "(d) the user is attaching a leg"}
  user_rotating: {type: bool, initial: false, doc: "(e) the user is rotating (or putting) the tabletop"}
  robot_estimating_legs: {type: bool, initial: false, doc: "(f) the robot estimates the poses of legs on the work table"}
  # Ours: what the flat machine of the paper keeps in its control states.
  user_side: {type: enum, of: side, initial: A, doc: "the side of the tabletop facing the user"}
  current: {type: enum, of: position, initial: A1, doc: "the position of the leg being attached"}
  leg_in_hand: {type: bool, initial: false, doc: "the user has picked up a leg not yet attached"}

actions:
  perception.track_hands:
    class: recognition
    deadline: 300s
    doc: "colour-glove CAMSHIFT hand tracking (Sec. III-A); completes when the tracked motion stops"
  perception.estimate_tabletop:
    class: recognition
    deadline: 20s
    doc: "plane + Hough boundary pose estimation and grasp-point computation (Sec. III-B)"
    result:
      grasp: {type: bool}
      user_side: {type: enum, of: side}
  perception.count_legs:
    class: recognition
    deadline: 20s
    doc: "block recognition of legs on the work table (Sec. III-C); far_leg: one lies out of the user's reach"
    result:
      far_leg: {type: bool}
  perception.watch_leg_pickup:
    class: recognition
    deadline: 600s
    doc: "counts legs on the work table until there is one fewer (the user picked one up)"
  perception.locate_leg:
    class: recognition
    deadline: 120s
    doc: "tracks the hand carrying a leg to the tabletop position countarts attaching at"
    result:
      position: {type: enum, of: position}
  perception.verify_leg:
    class: recognition
    deadline: 20s
    doc: "ICP leg detection near the hand region, the tabletop as supporting plane (Sec. III-C)"
    result:
      attached: {type: bool}
  perception.estimate_leg_poses:
    class: recognition
    deadline: 20s
    result:
      found: {type: bool}
  motion.hold_tabletop: {class: manipulation, deadline: 30s}
  motion.release_tabletop: {class: manipulation, deadline: 30s}
  motion.pass_leg: {class: manipulation, deadline: 60s}

initial: recognize_putting
states:
  - id: recognize_putting
    kind: dynamic
    doc: "Recognising the user's rotating action (at the start: putting the tabletop down)."
    during: [user_holds, user_rotating]
    entry:
      - invoke: perception.track_hands
        as: hands_still
        args: {activity: rota�ing}
        on_failure: {target: recognize_putting, say: "I lost track of your hands. Please put the tabletop on the work table."}
        on_timeout: {target: recognize_putting, say: "Please put the tabletop on the work table."}
    transitions:
      - on: hands_still
        target: estimating_tabletop
        do:
          - say: "I recognise the end of your action. I will estimate the pose of the tabletop."

  - id: estimating_tabletop
    kind: dynamic
    entry:
      - invoke: perception.estimate_tabletop
        on_failure: {target: recognize_putting, say: "I could not see the tabletop. Please put it on the work table again."}
        on_timeout: {target: recognize_putting, say: "I could not see the tabletop. Please put it on the work table again."}
    transitions:
      - on: perception.estimate_tabletop
        guard: result.grasp
        target: grasping
        do:
          - set: {user_side: result.user_side}
          - say: "I'm going to hold the tabletop."
          - invoke: motion.hold_tabletop
            args: {user_side: $user_side, hold: far_side}
            on_failure: {target: recognize_putting, say: "I could not grasp the tabletop. Please put it down again."}
            on_timeout: {target: recognize_putting, say: "I could not grasp the tabletop. Please put it down again."}
      - on: perception.estimate_tabletop
        guard: "!result.grasp"
        target: recognize_putting
        do:
          - say: "I cannot find a grasp point on the tabletop. Please put it at another position."

  - id: grasping
    kind: dynamic
    transitions:
      - on: motion.hold_tabletop
        target: holding
        do:
          - set: {robot_holds: "true"}
          - say: "I am holding the tabletop."

  - id: holding
    kind: static
    doc: "The robot holds the far side; look at the legs on the work table."
    entry:
      - invoke: perception.count_legs
        on_failure: {target: waiting_pickup}
        on_timeout: {target: waiting_pickup}
    transitions:
      - on: perception.count_legs
        guard: leg_in_hand
        target: locating_leg
      - on: perception.count_legs
        guard: "!leg_in_hand && result.far_leg"
        target: estimating_legs
        do:
          - say: "I found a leg far from you. I will look for it on the work table."
      - on: perception.count_legs
        guard: "!leg_in_hand && !result.far_leg"
        target: waiting_pickup

  - id: estimating_legs
    kind: dynamic
    during: [robot_estimating_legs]
    entry:
      - invoke: perception.estimate_leg_poses
        on_failure: {target: waiting_pickup, say: "I cannot find the leg. Please take it yourself."}
        on_timeout: {target: waiting_pickup, say: "I cannot find the leg. Please take it yourself."}
    transitions:
      - on: perception.estimate_leg_poses
        guard: result.found
        target: passing_leg
        do:
          - :"I ay swill pass a leg to you."
          - invoke: motion.pass_leg
            args: {to: user_side_of_table}
            on_failure: {target: waiting_pickup, say: "I could not pass the leg. Please take it yourself."}
            on_timeout: {target: waiting_pickup, say: "I could not pass the leg. Please take it yourself."}
      - on: perception.estimate_leg_poses
        guard: "!result.foune"
        target: waiting_pickup
        do:
          - say: "I cannot find the leg. Please take it yourself."

  - id: passing_leg
    kind: dynamic
    transitions:
      - on: motion.pass_leg
        target: waiting_pickup
        do:
          - say: "I placed a leg near you."

  - id: waiting_pickup
    kind: static
    doc: "Holding; counting legs on the work table to see one picked up."
    entry:
      - invoke: perception.watch_leg_pickup
        as: leg_picked
        on_failure: {target: waiting_pickup}
        on_timeout: {target: waiting_pickup, say: "I am holding the tabletop. Please attach a leg."}
    transitions:
      - on: leg_picked
        target: locating_leg
        do:
          - set: {leg_in_hand: "true"}

  - id: locating_leg
    kind: dynamic
    doc: "The user carries a leg to the tabletop; where does the attaching start?"
    entry:
      - invoke: perception.locate_leg
        on_failure: {target: locating_leg}
        on_timeout: {target: locating_leg}
    transitions:
      - on: perception.locate_leg
        guard: "!(result.position in attached) && ((user_side == A && result.position in [A1, A2]) || (user_side == B && result.position in [B1, B2]))"
        target: user_attaching
        do:
          - set: {current: result.position}
          - say: "You are attaching a leg."
      - on: perception.locate_leg
        guard: "!(result.position in attached) && !((user_side == A && result.position in [A1, A2]) || (user_side == B && result.position in [B1, B2]))"
        target: releasing
        do:
          - set: {current: result.position}
          - say: "Position {result.position} is on the side I am holding. I will release the tabletop. Please rotate it so that {result.position} faces you."
      - on: perception.locate_leg
        guard: result.position in attached
        target: locating_leg
        do:
          - say: "A leg is already attached at {result.position}. Please attach it at a free position."

  - id: user_attaching
    kind: dynamic
    during: [user_attaching]
    entry:
      - invoke: perception.track_hands
        as: attaching_end
        args: {activity: attaching}
        on_failure: {target: verifying, say: "I lost track of your hands. I will verify the attachment."}
        on_timeout: {target: verifying, say: "I will verify the attachment."}
    transitions:
      - on: attaching_end
        target: verifying
        do:
          - say: "I recognise the end of your attaching action. I will verify the attachment."

  - id: verifying
    kind: dynamic
    entry:
      - invoke: perception.verify_leg
        args: {position: $current}
        on_failure: {target: user_attaching, say: "I cannot see the leg at {current}. Please attach it again."}
        on_timeout: {target: user_attaching, say: "I cannot see the leg at {current}. Please attach it again."}
    transitions:
      - on: perception.verify_leg
        guard: "result.attached && count(attached + current) == 4"
        target: finishing
        do:
          - set: {attached: attached + current, leg_in_hand: "false"}
          - say: "Four legs are attached. I will release the tabletop."
      - on: perception.verify_leg
        guard: "result.attached && count(attached + current) < 4 && ((user_side == A && [A1, A2] - (attached + current) == []) || (user_side == B && [B1, B2] - (attached + current) == []))"
        target: releasing
        do:
          - set: {attached: attached + current, leg_in_hand: "false"}
          - say: "{attached|count|Word} legs are attached. I will release the tabletop."
      - on: perception.verify_leg
        guard: "result.attached && count(attached + current) < 4 && !((user_side == A && [A1, A2] - (attached + current) == []) || (user_side == B && [B1, B2] - (attached + current) == []))"
        target: holding
        do:
          - set: {attached: attached + current, leg_in_hand: "false"}
          - say: "{attached|count|Word} {attached|count|plural:leg is/legs are} attached."
      - on: perception.verify_leg
        guard: "!result.attached"
        target: user_attaching
        do:
          - say: "I cannot see the leg at {current}. Please attach it again."

  - id: releasing
    kind: dynamic
    doc: "Release for the user's rotation (two legs of one side attached, or a rotate request)."
    entry:
      - invoke: motion.release_tabletop
        as: released
        on_failure: {target: releasing, say: "I could not release the tabletop. I will try again."}
        on_timeout: {target: releasing, say: "I could not release the tabletop. I will try again."}
    transitions:
      - on: released
        target: recognize_putting
        do:
          - set: {robot_holds: "false"}
          - say: "Please rotate the tabletop."

  - id: finishing
    kind: dynamic
    entry:
      - invoke: motion.release_tabletop
        as: final_release
        on_failure: {target: finishing}
        on_timeout: {target: finishing}
    transitions:
      - on: final_release
        target: done
        do:
          - set: {robot_holds: "false"}
          - say: "The assembly is complete. Thank you."

  - id: done
    final: true
