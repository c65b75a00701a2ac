# config/objects/crusher.yaml — object information of the crusher cell (paper 001,
# Table II fields: weight, position, dimension, grasping status) and the target locations
# the tasks name. Positions are in the robot base frame (mm), on fixed kitting-tray places
# (paper Fig. 6). grasp_types lists the grippers that can hold the part as it lies (the
# kitting trays orient small parts for the Panda's parallel gripper); grasping_status is
# the initial 0 = not grasped / 1 = grasped. Values are ours, not the paper's.
version: 1
objects:
  - {id: shaft, weight_kg: 0.35, position_mm: [-420, 250, 20], dimension_mm: [220, 12, 12], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: blade_1, weight_kg: 0.05, position_mm: [-310, 250, 20], dimension_mm: [60, 60, 2], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: blade_2, weight_kg: 0.05, position_mm: [-200, 250, 20], dimension_mm: [60, 60, 2], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: blade_3, weight_kg: 0.05, position_mm: [-90, 250, 20], dimension_mm: [60, 60, 2], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: blade_4, weight_kg: 0.05, position_mm: [20, 250, 20], dimension_mm: [60, 60, 2], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: blade_5, weight_kg: 0.05, position_mm: [130, 250, 20], dimension_mm: [60, 60, 2], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: spacer_1, weight_kg: 0.02, position_mm: [240, 250, 20], dimension_mm: [20, 20, 8], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: spacer_2, weight_kg: 0.02, position_mm: [350, 250, 20], dimension_mm: [20, 20, 8], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: spacer_3, weight_kg: 0.02, position_mm: [-420, 370, 20], dimension_mm: [20, 20, 8], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: spacer_4, weight_kg: 0.02, position_mm: [-310, 370, 20], dimension_mm: [20, 20, 8], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: shaft_side_plate, weight_kg: 0.15, position_mm: [-200, 370, 20], dimension_mm: [70, 70, 4], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: nut, weight_kg: 0.01, position_mm: [-90, 370, 20], dimension_mm: [10, 10, 6], grasp_types: [hand], grasping_status: 0}
  - {id: case, weight_kg: 0.9, position_mm: [20, 370, 20], dimension_mm: [160, 120, 110], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: assembled_shaft, weight_kg: 0.75, position_mm: [0, 500, 50], dimension_mm: [220, 60, 60], grasp_types: [parallel, hand, two_hand], grasping_status: 0}
  - {id: left_side_plate, weight_kg: 0.3, position_mm: [240, 370, 20], dimension_mm: [150, 110, 5], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: right_side_plate, weight_kg: 0.3, position_mm: [350, 370, 20], dimension_mm: [150, 110, 5], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: motor, weight_kg: 1.6, position_mm: [-420, 490, 20], dimension_mm: [90, 90, 120], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: motor_attachment, weight_kg: 0.4, position_mm: [-310, 490, 20], dimension_mm: [110, 110, 25], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: motor_coupler, weight_kg: 0.08, position_mm: [-200, 490, 20], dimension_mm: [30, 30, 25], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: shaft_coupler, weight_kg: 0.08, position_mm: [-90, 490, 20], dimension_mm: [30, 30, 25], grasp_types: [parallel, hand], grasping_status: 0}
  - {id: assembled_motor, weight_kg: 2.3, position_mm: [-250, 500, 50], dimension_mm: [110, 110, 170], grasp_types: [two_hand], grasping_status: 0}
  - {id: screws_left, weight_kg: 0.004, position_mm: [130, 490, 20], dimension_mm: [4, 4, 12], grasp_types: [hand], grasping_status: 0}
  - {id: screws_right, weight_kg: 0.004, position_mm: [240, 490, 20], dimension_mm: [4, 4, 12], grasp_types: [hand], grasping_status: 0}
  - {id: screws_attachment, weight_kg: 0.004, position_mm: [350, 490, 20], dimension_mm: [4, 4, 12], grasp_types: [hand], grasping_status: 0}
  - {id: screws_motor_coupler, weight_kg: 0.004, position_mm: [-420, 610, 20], dimension_mm: [4, 4, 12], grasp_types: [hand], grasping_status: 0}
  - {id: screws_shaft_coupler, weight_kg: 0.004, position_mm: [-310, 610, 20], dimension_mm: [4, 4, 12], grasp_types: [hand], grasping_status: 0}
  - {id: screws_final, weight_kg: 0.004, position_mm: [-200, 610, 20], dimension_mm: [4, 4, 12], grasp_types: [hand], grasping_status: 0}
locations:
  - {id: shaft_tray, position_mm: [0, 500, 50]}
  - {id: case_fixture, position_mm: [150, 550, 80]}
  - {id: case_left, position_mm: [80, 550, 80]}
  - {id: case_right, position_mm: [220, 550, 80]}
  - {id: motor_tray, position_mm: [-250, 500, 50]}
