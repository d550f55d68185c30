<?xml version="1.0"?>
<package format="3">
  <name>hood_cloth</name>
  <version>0.1.0</version>
  <description>
    Garment and cloth simulation with a learned, physics-supervised hierarchical graph network
    (HOOD), with an exact implicit Newton reference solver, for live use on robots and in
    motion-capture pipelines.
  </description>
  <maintainer email="hood-cloth@example.org">hood_cloth developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>rosbag</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_eigen</depend>
  <depend>eigen</depend>
  <depend>assimp</depend>
  <depend>urdfdom</depend>
  <depend>yaml-cpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>diagnostic_updater</depend>
  <depend>diagnostic_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>bullet</depend>  <!-- hood_peers only; MuJoCo (libmujoco-dev) has no rosdep key: scripts/install_deps.sh -->

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
