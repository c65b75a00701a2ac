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

# Workload model (paper 001 Eq. 4): E = sum_i 1/2 k_i (theta_i - theta_i*)^2 over these
# joints, angles in degrees. rest_deg is REBA's most ergonomic posture (trunk 0, neck 10,
# upper arm 0, elbow 80, wrist 0). edge_deg is the edge of each joint's worst REBA band
# (trunk flexion > 60; neck flexion > 20; upper arm > 90; lower arm outside 60-100, taken
# at 100; wrist > 15). Calibration: every joint gets an equal share of energy_at_edges at
# its edge, k_i = 2 * (energy_at_edges / 8) / (edge_i - rest_i)^2, so E = 0.5 when every
# joint sits at its edge (docs/allocation.md, "Calibration").
workload:
  energy_at_edges: 0.5
  joints:
    trunk:          {rest_deg: 0,  edge_deg: 60}
    neck:           {rest_deg: 10, edge_deg: 20}
    shoulder_left:  {rest_deg: 0,  edge_deg: 90}
    shoulder_right: {rest_deg: 0,  edge_deg: 90}
    elbow_left:     {rest_deg: 80, edge_deg: 100}
    elbow_right:    {rest_deg: 80, edge_deg: 100}
    wrist_left:     {rest_deg: 0,  edge_deg: 15}
    wrist_right:    {rest_deg: 0,  edge_deg: 15}
