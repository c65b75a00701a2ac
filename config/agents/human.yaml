# config/agents/human.yaml — agent information of the worker (paper 001, Table I fields).
# Read by plugins/allocation (capability, Eqs. 2-3). Units in the key names.
# Values are nominal for an adult worker at the crusher table (our choice, documented in
# docs/allocation.md); the paper gives the fields, not the worker's values.
version: 1
id: human
kind: human
base_position_mm: [0, 1100, 0]   # standing across the table from the robot
payload_kg: 10.0                  # one-hand repeated lifting, well under NIOSH 23 kg
precision_mm: 0.5                 # placement repeatability by hand with visual feedback
reach_mm: 1000                    # arm reach plus a step along the table, from base_position_mm
speed_mm_s: 1000
force_range_n: [0, 150]
gripper_types: [hand, two_hand]   # what the agent can grasp with
gripping_force_n: 300
tools: [screwdriver]
