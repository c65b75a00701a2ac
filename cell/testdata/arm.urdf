<?xml version="1.0"?>
<!-- cell/testdata/arm.urdf: a two-link test arm for cell_test (not a real robot). -->
<robot name="arm">
  <link name="base_link"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="tool"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="1.0" effort="10"/>
  </joint>
</robot>
