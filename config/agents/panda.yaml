# config/agents/panda.yaml — agent information of the Franka Emika Panda (paper 001,
# Table I fields). Read by plugins/allocation (capability, Eqs. 2-3).
# Payload, reach, gripping force from the Panda datasheet; the paper's Panda carries
# no screwdriver (Sec. III), so tools is empty.
version: 1
id: panda
kind: robot
base_position_mm: [0, 0, 0]
payload_kg: 3.0
precision_mm: 0.1                 # pose repeatability
reach_mm: 855
speed_mm_s: 2000                  # Cartesian end-effector limit
force_range_n: [0, 70]
gripper_types: [parallel]         # Franka Hand, parallel two-finger gripper
gripping_force_n: 70              # continuous force of the Franka Hand
tools: []
