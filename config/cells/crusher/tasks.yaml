# config/cells/crusher/tasks.yaml — the 28 tasks of the crusher unit assembly (paper 001,
# Table IV, Fig. 7): precedence, human-only set, the elementary tasks with their
# requirements (Eqs. 2-3 capability), instruction text, expected durations per agent,
# and the worker's posture per task (Eq. 4 workload).
#
# The one task file of the crusher cell: the task model (daemon/model), the allocation
# plugin (plugins/allocation) and the benchmark (bench/alloc_bench) all read it.
# Schema, precedence choice, the Table IV inconsistencies and the duration calibration:
# docs/allocation.md. Objects and locations named here are defined in
# config/objects/crusher.yaml, agents in config/agents/{human,panda}.yaml.
#
# duration_s values are OUR OWN, calibrated (docs/allocation.md, "Calibration") so that the
# paper's greedy rule gives about the paper's improvement over sequential; they are not
# measured values from the paper. robot: null means the robot cannot do the task.
# ergonomics names a profile in ergonomic_profiles: joint angles in degrees (trunk and
# neck flexion, upper-arm flexion, elbow flexion, wrist flexion/extension magnitude).
version: 1
cell: crusher
ergonomic_profiles:
  p_low_reach: {trunk: 30, neck: 25, shoulder_left: 50, shoulder_right: 50, elbow_left: 100, elbow_right: 100,
    wrist_left: 10, wrist_right: 10}
  p_fine_bent: {trunk: 20, neck: 25, shoulder_left: 30, shoulder_right: 30, elbow_left: 95, elbow_right: 95,
    wrist_left: 12, wrist_right: 12}
  p_lift_bent: {trunk: 35, neck: 20, shoulder_left: 55, shoulder_right: 55, elbow_left: 100, elbow_right: 100,
    wrist_left: 10, wrist_right: 10}
  p_overhead: {trunk: 30, neck: 28, shoulder_left: 80, shoulder_right: 80, elbow_left: 110, elbow_right: 110,
    wrist_left: 15, wrist_right: 15}
  p_screw_bent: {trunk: 25, neck: 25, shoulder_left: 30, shoulder_right: 40, elbow_left: 95, elbow_right: 100,
    wrist_left: 10, wrist_right: 18}
  p_screw_side: {trunk: 20, neck: 22, shoulder_left: 35, shoulder_right: 45, elbow_left: 90, elbow_right: 100,
    wrist_left: 10, wrist_right: 18}
  p_lift_twist: {trunk: 30, neck: 20, shoulder_left: 50, shoulder_right: 50, elbow_left: 90, elbow_right: 90,
    wrist_left: 12, wrist_right: 12}
tasks:
- id: T1
  name: Pick and place shaft
  branch: shaft
  after: []
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: shaft}
    - kind: grasp
      object: shaft
      requires: {payload_kg: 0.35}
  - name: place
    elementary:
    - kind: move_to_target
      object: shaft
      target: shaft_tray
      requires: {precision_mm: 2.0}
    - {kind: release, object: shaft}
  instruction: Take the shaft and place it on the shaft in the shaft tray.
  duration_s: {human: 4.0, robot: 5.2}
  ergonomics: p_low_reach
- id: T2
  name: Pick and place blade 1
  branch: shaft
  after: [T1]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: blade_1}
    - kind: grasp
      object: blade_1
      requires: {payload_kg: 0.05}
  - name: place
    elementary:
    - kind: move_to_target
      object: blade_1
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: blade_1}
  instruction: Take the blade 1 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T3
  name: Pick and place spacer 1
  branch: shaft
  after: [T2]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: spacer_1}
    - kind: grasp
      object: spacer_1
      requires: {payload_kg: 0.02}
  - name: place
    elementary:
    - kind: move_to_target
      object: spacer_1
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: spacer_1}
  instruction: Take the spacer 1 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.0, robot: 2.7}
  ergonomics: p_fine_bent
- id: T4
  name: Pick and place blade 2
  branch: shaft
  after: [T3]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: blade_2}
    - kind: grasp
      object: blade_2
      requires: {payload_kg: 0.05}
  - name: place
    elementary:
    - kind: move_to_target
      object: blade_2
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: blade_2}
  instruction: Take the blade 2 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T5
  name: Pick and place spacer 2
  branch: shaft
  after: [T4]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: spacer_2}
    - kind: grasp
      object: spacer_2
      requires: {payload_kg: 0.02}
  - name: place
    elementary:
    - kind: move_to_target
      object: spacer_2
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: spacer_2}
  instruction: Take the spacer 2 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.0, robot: 2.7}
  ergonomics: p_fine_bent
- id: T6
  name: Pick and place blade 3
  branch: shaft
  after: [T5]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: blade_3}
    - kind: grasp
      object: blade_3
      requires: {payload_kg: 0.05}
  - name: place
    elementary:
    - kind: move_to_target
      object: blade_3
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: blade_3}
  instruction: Take the blade 3 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T7
  name: Pick and place spacer 3
  branch: shaft
  after: [T6]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: spacer_3}
    - kind: grasp
      object: spacer_3
      requires: {payload_kg: 0.02}
  - name: place
    elementary:
    - kind: move_to_target
      object: spacer_3
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: spacer_3}
  instruction: Take the spacer 3 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.0, robot: 2.7}
  ergonomics: p_fine_bent
- id: T8
  name: Pick and place blade 4
  branch: shaft
  after: [T7]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: blade_4}
    - kind: grasp
      object: blade_4
      requires: {payload_kg: 0.05}
  - name: place
    elementary:
    - kind: move_to_target
      object: blade_4
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: blade_4}
  instruction: Take the blade 4 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T9
  name: Pick and place spacer 4
  branch: shaft
  after: [T8]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: spacer_4}
    - kind: grasp
      object: spacer_4
      requires: {payload_kg: 0.02}
  - name: place
    elementary:
    - kind: move_to_target
      object: spacer_4
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: spacer_4}
  instruction: Take the spacer 4 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.0, robot: 2.7}
  ergonomics: p_fine_bent
- id: T10
  name: Pick and place blade 5
  branch: shaft
  after: [T9]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: blade_5}
    - kind: grasp
      object: blade_5
      requires: {payload_kg: 0.05}
  - name: place
    elementary:
    - kind: move_to_target
      object: blade_5
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: blade_5}
  instruction: Take the blade 5 and place it on the shaft in the shaft tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T11
  name: Pick and place left side plate
  branch: shaft
  after: [T10]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: shaft_side_plate}
    - kind: grasp
      object: shaft_side_plate
      requires: {payload_kg: 0.15}
  - name: place
    elementary:
    - kind: move_to_target
      object: shaft_side_plate
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: shaft_side_plate}
  instruction: Take the shaft side plate and place it on the shaft in the shaft tray.
  duration_s: {human: 4.0, robot: 3.6}
  ergonomics: p_fine_bent
- id: T12
  name: Pick and screw nut
  branch: shaft
  after: [T11]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: nut}
    - kind: grasp
      object: nut
      requires: {payload_kg: 0.01}
  - name: screw
    elementary:
    - kind: move_to_target
      object: nut
      target: shaft_tray
      requires: {precision_mm: 0.5}
    - kind: screw
      object: nut
      target: shaft_tray
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Pick and screw nut with the screwdriver (on the shaft in the shaft tray).
  duration_s: {human: 6.0, robot: null}
  ergonomics: p_screw_bent
- id: T13
  name: Pick and place case
  branch: shaft
  after: [T12]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: case}
    - kind: grasp
      object: case
      requires: {payload_kg: 0.9}
  - name: place
    elementary:
    - kind: move_to_target
      object: case
      target: case_fixture
      requires: {precision_mm: 3.0}
    - {kind: release, object: case}
  instruction: Take the case and place it in the case on the fixture.
  duration_s: {human: 4.0, robot: 3.6}
  ergonomics: p_low_reach
- id: T14
  name: Pick and place assembled shaft
  branch: shaft
  after: [T13]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: assembled_shaft}
    - kind: grasp
      object: assembled_shaft
      requires: {payload_kg: 0.75}
  - name: place
    elementary:
    - kind: move_to_target
      object: assembled_shaft
      target: case_fixture
      requires: {precision_mm: 1.0}
    - {kind: release, object: assembled_shaft}
  instruction: Take the assembled shaft and place it in the case on the fixture.
  duration_s: {human: 5.0, robot: 4.5}
  ergonomics: p_lift_bent
- id: T15
  name: Pick and place left side plate
  branch: shaft
  after: [T14]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: left_side_plate}
    - kind: grasp
      object: left_side_plate
      requires: {payload_kg: 0.3}
  - name: place
    elementary:
    - kind: move_to_target
      object: left_side_plate
      target: case_left
      requires: {precision_mm: 1.0}
    - {kind: release, object: left_side_plate}
  instruction: Take the left side plate and place it on the left side of the case.
  duration_s: {human: 4.5, robot: 6.8}
  ergonomics: p_lift_bent
- id: T16
  name: Screw left side plate
  branch: shaft
  after: [T15]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: screw
    elementary:
    - kind: move_to_target
      object: screws_left
      target: case_left
      requires: {precision_mm: 0.5}
    - kind: screw
      object: screws_left
      target: case_left
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Screw left side plate with the screwdriver (on the left side of the case).
  duration_s: {human: 9.0, robot: null}
  ergonomics: p_screw_side
- id: T17
  name: Pick and place right side plate
  branch: shaft
  after: [T14]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: right_side_plate}
    - kind: grasp
      object: right_side_plate
      requires: {payload_kg: 0.3}
  - name: place
    elementary:
    - kind: move_to_target
      object: right_side_plate
      target: case_right
      requires: {precision_mm: 1.0}
    - {kind: release, object: right_side_plate}
  instruction: Take the right side plate and place it on the right side of the case.
  duration_s: {human: 4.5, robot: 4.0}
  ergonomics: p_lift_bent
- id: T18
  name: Screw right side plate
  branch: shaft
  after: [T17]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: screw
    elementary:
    - kind: move_to_target
      object: screws_right
      target: case_right
      requires: {precision_mm: 0.5}
    - kind: screw
      object: screws_right
      target: case_right
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Screw right side plate with the screwdriver (on the right side of the case).
  duration_s: {human: 9.0, robot: null}
  ergonomics: p_screw_side
- id: T19
  name: Pick and place motor
  branch: motor
  after: []
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: motor}
    - kind: grasp
      object: motor
      requires: {payload_kg: 1.6}
  - name: place
    elementary:
    - kind: move_to_target
      object: motor
      target: motor_tray
      requires: {precision_mm: 2.0}
    - {kind: release, object: motor}
  instruction: Take the motor and place it on the motor in the motor tray.
  duration_s: {human: 5.0, robot: 7.5}
  ergonomics: p_lift_bent
- id: T20
  name: Pick and place motor attachment
  branch: motor
  after: [T19]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: motor_attachment}
    - kind: grasp
      object: motor_attachment
      requires: {payload_kg: 0.4}
  - name: place
    elementary:
    - kind: move_to_target
      object: motor_attachment
      target: motor_tray
      requires: {precision_mm: 1.0}
    - {kind: release, object: motor_attachment}
  instruction: Take the motor attachment and place it on the motor in the motor tray.
  duration_s: {human: 5.0, robot: 4.5}
  ergonomics: p_overhead
- id: T21
  name: Screw motor attachment
  branch: motor
  after: [T20]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: screw
    elementary:
    - kind: move_to_target
      object: screws_attachment
      target: motor_tray
      requires: {precision_mm: 0.5}
    - kind: screw
      object: screws_attachment
      target: motor_tray
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Screw motor attachment with the screwdriver (on the motor in the motor tray).
  duration_s: {human: 8.0, robot: null}
  ergonomics: p_screw_bent
- id: T22
  name: Pick and place motor coupler
  branch: motor
  after: [T21]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: motor_coupler}
    - kind: grasp
      object: motor_coupler
      requires: {payload_kg: 0.08}
  - name: place
    elementary:
    - kind: move_to_target
      object: motor_coupler
      target: motor_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: motor_coupler}
  instruction: Take the motor coupler and place it on the motor in the motor tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T23
  name: Screw motor coupler
  branch: motor
  after: [T22]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: screw
    elementary:
    - kind: move_to_target
      object: screws_motor_coupler
      target: motor_tray
      requires: {precision_mm: 0.5}
    - kind: screw
      object: screws_motor_coupler
      target: motor_tray
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Screw motor coupler with the screwdriver (on the motor in the motor tray).
  duration_s: {human: 7.0, robot: null}
  ergonomics: p_screw_bent
- id: T24
  name: Pick and place shaft coupler
  branch: motor
  after: [T23]
  human_only: false
  human_only_reason: ''
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: shaft_coupler}
    - kind: grasp
      object: shaft_coupler
      requires: {payload_kg: 0.08}
  - name: place
    elementary:
    - kind: move_to_target
      object: shaft_coupler
      target: motor_tray
      requires: {precision_mm: 0.5}
    - {kind: release, object: shaft_coupler}
  instruction: Take the shaft coupler and place it on the motor in the motor tray.
  duration_s: {human: 3.5, robot: 3.1}
  ergonomics: p_fine_bent
- id: T25
  name: Screw shaft coupler
  branch: motor
  after: [T24]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: screw
    elementary:
    - kind: move_to_target
      object: screws_shaft_coupler
      target: motor_tray
      requires: {precision_mm: 0.5}
    - kind: screw
      object: screws_shaft_coupler
      target: motor_tray
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Screw shaft coupler with the screwdriver (on the motor in the motor tray).
  duration_s: {human: 7.0, robot: null}
  ergonomics: p_screw_bent
- id: T26
  name: Pick and place assembled motor
  branch: final
  after: [T16, T18, T25]
  human_only: true
  human_only_reason: 'sub-assembly manipulation: the assembled motor has no grasp feature for the Panda
    parallel gripper and is not on a kitting tray (paper Sec. IV)'
  subtasks:
  - name: pick
    elementary:
    - {kind: move_to_object, object: assembled_motor}
    - kind: grasp
      object: assembled_motor
      requires: {payload_kg: 2.3}
  - name: place
    elementary:
    - kind: move_to_target
      object: assembled_motor
      target: case_fixture
      requires: {precision_mm: 1.0}
    - {kind: release, object: assembled_motor}
  instruction: Take the assembled motor and place it in the case on the fixture.
  duration_s: {human: 6.0, robot: null}
  ergonomics: p_lift_twist
- id: T27
  name: Connect motor to shaft
  branch: final
  after: [T26]
  human_only: true
  human_only_reason: 'sub-assembly manipulation: aligning the motor with the shaft coupler needs two hands
    (paper Sec. IV)'
  subtasks:
  - name: connect
    elementary:
    - kind: move_to_target
      object: assembled_motor
      target: case_fixture
      requires: {precision_mm: 0.5}
    - kind: connect
      object: assembled_motor
      target: case_fixture
      requires: {gripper: two_hand, force_n: 40.0}
  instruction: 'Connect motor to shaft: push the assembled motor onto the shaft coupler until it seats.'
  duration_s: {human: 5.0, robot: null}
  ergonomics: p_lift_twist
- id: T28
  name: Screw motor to shaft
  branch: final
  after: [T27]
  human_only: true
  human_only_reason: needs a screwdriver; the Panda has none (paper Sec. III)
  subtasks:
  - name: screw
    elementary:
    - kind: move_to_target
      object: screws_final
      target: case_fixture
      requires: {precision_mm: 0.5}
    - kind: screw
      object: screws_final
      target: case_fixture
      requires: {tool: screwdriver, force_n: 20.0}
  instruction: Screw motor to shaft with the screwdriver (in the case on the fixture).
  duration_s: {human: 8.0, robot: null}
  ergonomics: p_screw_side

