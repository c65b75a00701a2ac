# examples/allocation/shelf.yaml — a small shelf assembly for `hrc-alloc run` (the format is
# docs/allocation.md, "Your own instance file"). A worker and a UR5 arm; seconds per agent;
# a task names its predecessors in `after`; an agent without a duration (or null) cannot
# do the task; the worker's Eq. 4 energy per task as a number or as joint angles.
name: shelf
agents: {alice: human, ur5: robot}
workload: {limit: 0.3}           # E_L; recovery_rate, excess_cap, rest_energy optional
tasks:
  - id: frame_left
    duration: {alice: 6.0, ur5: 7.5}
    energy: 0.25
  - id: frame_right
    duration: {alice: 6.0, ur5: 7.5}
    energy: 0.25
  - id: cross_bar
    after: [frame_left, frame_right]
    duration: {alice: 4.0, ur5: 5.0}
    posture: {trunk: 30, neck: 25, shoulder_left: 45, shoulder_right: 45}
  - id: screw_bar                # needs the screwdriver: the worker only
    after: [cross_bar]
    duration: {alice: 8.0, ur5: null}
    energy: 0.35
  - id: shelf_1
    after: [cross_bar]
    duration: 5.0                # the same for every agent
    subtasks:                    # capability is the product over subtasks (Eq. 2)
      - {name: pick, capable: [alice, ur5]}
      - {name: place, capable: [alice, ur5]}
  - id: shelf_2
    after: [cross_bar]
    duration: {alice: 5.0, ur5: 4.0}
  - id: back_panel               # two hands to hold a large panel
    after: [shelf_1, shelf_2]
    duration: {alice: 7.0, ur5: 6.0}
    capable: [alice]
    energy: 0.4
  - id: inspect
    after: [screw_bar, back_panel]
    duration: {alice: 3.0, ur5: 2.0}
