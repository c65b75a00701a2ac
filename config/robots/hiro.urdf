<?xml version="1.0"?>
<!--
  config/robots/hiro.urdf - hrcd's HIRO-like humanoid for the simulated table cell:
  a 1-dof waist (CHEST_JOINT0), a 2-dof neck (HEAD_JOINT0 yaw, HEAD_JOINT1 pitch) carrying
  a head RGB-D camera, two 6-dof arms (LARM_JOINT0..5, RARM_JOINT0..5) with a parallel
  gripper each. Read by sim/robot (hrc_sim_robot); frames, joint order and choices:
  sim/robot/README.md.

  Where the figures come from: the kinematic figures - every joint's name, parent and
  child link, origin (xyz, rpy), axis and limit (lower, upper, velocity, effort) of
  CHEST_JOINT0, HEAD_JOINT0/1, LARM_JOINT0..5 and RARM_JOINT0..5, and the link tree - are
  taken from the public robot description of NEXTAGE OPEN (the open successor of Kawada's
  HIRO on the same hardware): file nextage_description/urdf/NextageOpen.urdf of the GitHub
  repository tork-a/rtmros_nextage.

  What is ours: everything else. No meshes and no inertial data of that file are used.
  The collision geometry (capsules, below), the masses (round figures) and inertias (a
  solid cylinder of the capsule's radius and length), the grippers (LARM_JOINT5_Link and
  RARM_JOINT5_Link are the palms; LHAND_*/RHAND_* fingers and joints), the grasp frames
  (LARM_GRASP, RARM_GRASP) and the head camera (HEAD_CAMERA) are hrcd's own.

  Capsule convention: URDF has no capsule. Every <collision name="capsule"> holds a
  <cylinder radius="r" length="l"/>: read it as a capsule whose segment is the cylinder's
  axis (the collision origin's z axis), l long and centred on the origin, swept by a
  sphere of radius r (so the capsule reaches r beyond each end of the cylinder).

  Base: WAIST is the root, fixed to the floor; CHEST_JOINT0 turns the torso about its
  z axis. Where WAIST stands in the cell is the user's base pose (sim/robot/README.md).

  Gripper: LHAND_JOINT (RHAND_JOINT) moves finger 0 along +y of the palm by q,
  0 <= q <= 0.025 m; LHAND_JOINT_MIMIC (RHAND_JOINT_MIMIC) mirrors it on finger 1, so the
  opening between the finger pads is 2 q, 0..0.05 m.
-->
<robot name="hrc_hiro">

  <!-- ===== waist, torso, neck, head ===== -->
  <link name="WAIST">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.0333" ixy="0" ixz="0" iyy="0.0333" iyz="0" izz="0.05"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="CHEST_JOINT0" type="revolute">
    <parent link="WAIST"/>
    <child link="CHEST_JOINT0_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.84489" upper="2.84489" velocity="1.91986" effort="100"/>
  </joint>

  <link name="CHEST_JOINT0_Link">
    <inertial>
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.0661" ixy="0" ixz="0" iyy="0.0661" iyz="0" izz="0.0676"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 0.23" rpy="0 0 0"/>
      <geometry><cylinder radius="0.13" length="0.22"/></geometry>
    </collision>
  </link>

  <joint name="HEAD_JOINT0" type="revolute">
    <parent link="CHEST_JOINT0_Link"/>
    <child link="HEAD_JOINT0_Link"/>
    <origin xyz="0 0 0.5695" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.22173" upper="1.22173" velocity="2.61799" effort="100"/>
  </joint>

  <link name="HEAD_JOINT0_Link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00021" ixy="0" ixz="0" iyy="0.00021" iyz="0" izz="0.00024"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </collision>
  </link>

  <joint name="HEAD_JOINT1" type="revolute">
    <parent link="HEAD_JOINT0_Link"/>
    <child link="HEAD_JOINT1_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.349066" upper="1.22173" velocity="4.36332" effort="100"/>
  </joint>

  <!-- The head: a capsule across (along y), the camera on its front face. -->
  <link name="HEAD_JOINT1_Link">
    <inertial>
      <origin xyz="0.01 0 0.07" rpy="1.5707963267949 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0028" ixy="0" ixz="0" iyy="0.0028" iyz="0" izz="0.005"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0.01 0 0.07" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.1" length="0.06"/></geometry>
    </collision>
  </link>

  <!-- Optical convention: z forward (the head's x), x right (the head's -y),
       y down (the head's -z) at the zero head pose. -->
  <joint name="HEAD_CAMERA_JOINT" type="fixed">
    <parent link="HEAD_JOINT1_Link"/>
    <child link="HEAD_CAMERA"/>
    <origin xyz="0.11 0 0.07" rpy="-1.5707963267949 0 -1.5707963267949"/>
  </joint>
  <link name="HEAD_CAMERA"/>

  <!-- ===== left arm ===== -->
  <joint name="LARM_JOINT0" type="revolute">
    <parent link="CHEST_JOINT0_Link"/>
    <child link="LARM_JOINT0_Link"/>
    <origin xyz="0 0.145 0.370296" rpy="-0.261799 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53589" upper="1.53589" velocity="3.00197" effort="100"/>
  </joint>

  <link name="LARM_JOINT0_Link">
    <inertial>
      <origin xyz="0 0.0475 0" rpy="1.5707963267949 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00215" ixy="0" ixz="0" iyy="0.00215" iyz="0" izz="0.00234"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0.0475 0" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.06" length="0.095"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT1" type="revolute">
    <parent link="LARM_JOINT0_Link"/>
    <child link="LARM_JOINT1_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.44346" upper="1.0472" velocity="2.32129" effort="100"/>
  </joint>

  <!-- Upper arm. -->
  <link name="LARM_JOINT1_Link">
    <inertial>
      <origin xyz="0 0.095 -0.125" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.00656" ixy="0" ixz="0" iyy="0.00656" iyz="0" izz="0.00166"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0.095 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.25"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT2" type="revolute">
    <parent link="LARM_JOINT1_Link"/>
    <child link="LARM_JOINT2_Link"/>
    <origin xyz="0 0.095 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.75762" upper="0" velocity="3.9968" effort="100"/>
  </joint>

  <!-- Elbow. -->
  <link name="LARM_JOINT2_Link">
    <inertial>
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267949 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00042" ixy="0" ixz="0" iyy="0.00042" iyz="0" izz="0.00075"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT3" type="revolute">
    <parent link="LARM_JOINT2_Link"/>
    <child link="LARM_JOINT3_Link"/>
    <origin xyz="-0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8326" upper="2.87979" velocity="4.60767" effort="100"/>
  </joint>

  <!-- Forearm. -->
  <link name="LARM_JOINT3_Link">
    <inertial>
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00255" ixy="0" ixz="0" iyy="0.00255" iyz="0" izz="0.000506"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.235"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT4" type="revolute">
    <parent link="LARM_JOINT3_Link"/>
    <child link="LARM_JOINT4_Link"/>
    <origin xyz="0 0 -0.235" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.74533" upper="1.74533" velocity="3.90954" effort="100"/>
  </joint>

  <!-- Wrist: from JOINT4's origin to JOINT5's, (-0.047, 0, -0.09), 0.1015 m. -->
  <link name="LARM_JOINT4_Link">
    <inertial>
      <origin xyz="-0.0235 0 -0.045" rpy="0 0.481267 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000503" ixy="0" ixz="0" iyy="0.000503" iyz="0" izz="0.00032"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="-0.0235 0 -0.045" rpy="0 0.481267 0"/>
      <geometry><cylinder radius="0.04" length="0.1015"/></geometry>
    </collision>
  </link>

  <joint name="LARM_JOINT5" type="revolute">
    <parent link="LARM_JOINT4_Link"/>
    <child link="LARM_JOINT5_Link"/>
    <origin xyz="-0.047 0 -0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.84489" upper="2.84489" velocity="5.23599" effort="100"/>
  </joint>

  <!-- Palm of the left gripper: a capsule across the fingers' travel (along y). -->
  <link name="LARM_JOINT5_Link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="1.5707963267949 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.000463" ixy="0" ixz="0" iyy="0.000463" iyz="0" izz="0.000551"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 -0.05" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>

  <joint name="LHAND_JOINT" type="prismatic">
    <parent link="LARM_JOINT5_Link"/>
    <child link="LHAND_FINGER0"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.025" velocity="0.05" effort="20"/>
  </joint>

  <link name="LHAND_FINGER0">
    <inertial>
      <origin xyz="0 0.01 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="7.92e-06" ixy="0" ixz="0" iyy="7.92e-06" iyz="0" izz="2.5e-06"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0.01 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>

  <joint name="LHAND_JOINT_MIMIC" type="prismatic">
    <parent link="LARM_JOINT5_Link"/>
    <child link="LHAND_FINGER1"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.025" velocity="0.05" effort="20"/>
    <mimic joint="LHAND_JOINT" multiplier="1" offset="0"/>
  </joint>

  <link name="LHAND_FINGER1">
    <inertial>
      <origin xyz="0 -0.01 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="7.92e-06" ixy="0" ixz="0" iyy="7.92e-06" iyz="0" izz="2.5e-06"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 -0.01 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>

  <!-- Grasp frame: between the finger pads; z along the approach (the palm's -z),
       x along the wrist's last axis, y along finger 0's travel reversed. -->
  <joint name="LARM_GRASP_JOINT" type="fixed">
    <parent link="LARM_JOINT5_Link"/>
    <child link="LARM_GRASP"/>
    <origin xyz="0 0 -0.11" rpy="3.14159265358979 0 0"/>
  </joint>
  <link name="LARM_GRASP"/>

  <!-- ===== right arm (the left mirrored in y; its own limits) ===== -->
  <joint name="RARM_JOINT0" type="revolute">
    <parent link="CHEST_JOINT0_Link"/>
    <child link="RARM_JOINT0_Link"/>
    <origin xyz="0 -0.145 0.370296" rpy="0.261799 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.53589" upper="1.53589" velocity="3.00197" effort="100"/>
  </joint>

  <link name="RARM_JOINT0_Link">
    <inertial>
      <origin xyz="0 -0.0475 0" rpy="1.5707963267949 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00215" ixy="0" ixz="0" iyy="0.00215" iyz="0" izz="0.00234"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 -0.0475 0" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.06" length="0.095"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT1" type="revolute">
    <parent link="RARM_JOINT0_Link"/>
    <child link="RARM_JOINT1_Link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.44346" upper="1.0472" velocity="2.32129" effort="100"/>
  </joint>

  <link name="RARM_JOINT1_Link">
    <inertial>
      <origin xyz="0 -0.095 -0.125" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.00656" ixy="0" ixz="0" iyy="0.00656" iyz="0" izz="0.00166"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 -0.095 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.25"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT2" type="revolute">
    <parent link="RARM_JOINT1_Link"/>
    <child link="RARM_JOINT2_Link"/>
    <origin xyz="0 -0.095 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.75762" upper="0" velocity="3.75246" effort="100"/>
  </joint>

  <link name="RARM_JOINT2_Link">
    <inertial>
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267949 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00042" ixy="0" ixz="0" iyy="0.00042" iyz="0" izz="0.00075"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267949 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT3" type="revolute">
    <parent link="RARM_JOINT2_Link"/>
    <child link="RARM_JOINT3_Link"/>
    <origin xyz="-0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.87979" upper="1.8326" velocity="4.60767" effort="100"/>
  </joint>

  <link name="RARM_JOINT3_Link">
    <inertial>
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00255" ixy="0" ixz="0" iyy="0.00255" iyz="0" izz="0.000506"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 -0.1175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.235"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT4" type="revolute">
    <parent link="RARM_JOINT3_Link"/>
    <child link="RARM_JOINT4_Link"/>
    <origin xyz="0 0 -0.235" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.74533" upper="1.74533" velocity="3.90954" effort="100"/>
  </joint>

  <link name="RARM_JOINT4_Link">
    <inertial>
      <origin xyz="-0.0235 0 -0.045" rpy="0 0.481267 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000503" ixy="0" ixz="0" iyy="0.000503" iyz="0" izz="0.00032"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="-0.0235 0 -0.045" rpy="0 0.481267 0"/>
      <geometry><cylinder radius="0.04" length="0.1015"/></geometry>
    </collision>
  </link>

  <joint name="RARM_JOINT5" type="revolute">
    <parent link="RARM_JOINT4_Link"/>
    <child link="RARM_JOINT5_Link"/>
    <origin xyz="-0.047 0 -0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.84489" upper="2.84489" velocity="5.23599" effort="100"/>
  </joint>

  <link name="RARM_JOINT5_Link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="1.5707963267949 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.000463" ixy="0" ixz="0" iyy="0.000463" iyz="0" izz="0.000551"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0 -0.05" rpy="1.5707963267949 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>

  <joint name="RHAND_JOINT" type="prismatic">
    <parent link="RARM_JOINT5_Link"/>
    <child link="RHAND_FINGER0"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.025" velocity="0.05" effort="20"/>
  </joint>

  <link name="RHAND_FINGER0">
    <inertial>
      <origin xyz="0 0.01 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="7.92e-06" ixy="0" ixz="0" iyy="7.92e-06" iyz="0" izz="2.5e-06"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 0.01 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>

  <joint name="RHAND_JOINT_MIMIC" type="prismatic">
    <parent link="RARM_JOINT5_Link"/>
    <child link="RHAND_FINGER1"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.025" velocity="0.05" effort="20"/>
    <mimic joint="RHAND_JOINT" multiplier="1" offset="0"/>
  </joint>

  <link name="RHAND_FINGER1">
    <inertial>
      <origin xyz="0 -0.01 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="7.92e-06" ixy="0" ixz="0" iyy="7.92e-06" iyz="0" izz="2.5e-06"/>
    </inertial>
    <collision name="capsule">
      <origin xyz="0 -0.01 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.04"/></geometry>
    </collision>
  </link>

  <joint name="RARM_GRASP_JOINT" type="fixed">
    <parent link="RARM_JOINT5_Link"/>
    <child link="RARM_GRASP"/>
    <origin xyz="0 0 -0.11" rpy="3.14159265358979 0 0"/>
  </joint>
  <link name="RARM_GRASP"/>

</robot>
