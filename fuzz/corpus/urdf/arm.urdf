<?xml version="1.0"?>
<!-- A small test body for the cloth_node rostests: a box base and an arm turning about z. -->
<robot name="test_arm">
  <link name="base">
    <collision>
      <origin xyz="0 0 0.1"/>
      <geometry><box size="0.2 0.2 0.2"/></geometry>
    </collision>
  </link>
  <link name="arm">
    <collision>
      <origin xyz="0.25 0 0"/>
      <geometry><box size="0.5 0.05 0.05"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="3"/>
  </joint>
</robot>
