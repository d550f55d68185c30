<?xml version="1.0"?>
<robot name="seed">
  <link name="base">
    <collision><origin xyz="0 0 0.1" rpy="0 0 0.5"/><geometry><box size="0.2 0.3 0.4"/></geometry></collision>
    <visual><geometry><sphere radius="0.1"/></geometry></visual>
  </link>
  <link name="upper">
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
  </link>
  <link name="hand">
    <visual><origin xyz="0 0 0.05"/><geometry><mesh filename="tetrahedron.obj" scale="0.1 0.1 0.1"/></geometry></visual>
  </link>
  <link name="finger_left">
    <collision><geometry><mesh filename="tetrahedron.stl" scale="0.02 -0.02 0.02"/></geometry></collision>
  </link>
  <link name="finger_right">
    <collision><geometry><mesh filename="package://hood_cloth/fuzz/corpus/mesh_files/square.ply"/></geometry></collision>
  </link>
  <link name="empty"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="10" velocity="2"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="upper"/><child link="hand"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="grip" type="prismatic">
    <parent link="hand"/><child link="finger_left"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.1"/>
  </joint>
  <joint name="grip_mimic" type="prismatic">
    <parent link="hand"/><child link="finger_right"/><axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.1"/><mimic joint="grip"/>
  </joint>
  <joint name="fixed" type="fixed"><parent link="base"/><child link="empty"/></joint>
</robot>
