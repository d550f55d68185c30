<launch>
  <!-- The live demo: the mannequin's default motion played in a loop from its bag (simulated
       time), robot_state_publisher for the body's links, cloth_node simulating the scene's
       garments, rviz showing both. Headless: rviz:=false (cloth_node then sleeps until
       something reads its outputs, e.g. rostopic echo /hood_cloth/skirt/mesh). -->
  <arg name="rviz" default="true"/>
  <arg name="nodelet" default="false" doc="run cloth_node as a nodelet in its own manager"/>
  <arg name="params" default="$(find hood_cloth)/config/node/default.yaml"/>
  <arg name="motion" default="$(find hood_cloth)/data/motions/train/walk_in_place.bag"/>
  <arg name="urdf" default="$(find hood_cloth)/data/mannequin/mannequin.urdf"/>
  <arg name="rate" default="1.0" doc="playback speed of the motion bag"/>

  <param name="use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(arg urdf)"/>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
  <!-- The bag's clock: a loop restarts simulated time, and tf listeners (cloth_node too) start over. -->
  <node pkg="rosbag" type="play" name="motion" args="--clock --loop --quiet -r $(arg rate) $(arg motion)"/>

  <node unless="$(arg nodelet)" pkg="hood_cloth" type="cloth_node" name="cloth_node" output="screen">
    <rosparam command="load" file="$(arg params)"/>
  </node>
  <group if="$(arg nodelet)">
    <node pkg="nodelet" type="nodelet" name="cloth_manager" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="cloth_node" output="screen"
          args="load hood_cloth/ClothNodelet cloth_manager">
      <rosparam command="load" file="$(arg params)"/>
    </node>
  </group>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find hood_cloth)/rviz/demo.rviz"/>
</launch>
