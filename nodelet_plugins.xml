<!-- Debian's (ROS 2) pluginlib finds lib<path>.so under the package prefix's lib/. -->
<library path="hood_cloth_nodelet">
  <class name="hood_cloth/ClothNodelet" type="hood_cloth::ClothNodelet" base_class_type="nodelet::Nodelet">
    <description>
      Live garment simulation (the same ClothNode class as cloth_node): body frames in
      (JointState + URDF, BodyMesh, or tf), garment marker, mesh and point cloud out.
    </description>
  </class>
</library>
