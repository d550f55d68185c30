<launch>
  <!-- Self-supervised training with trainer_node: the training YAML is loaded as the node's
       ~config parameters; progress on /trainer_node/progress (hood_cloth/TrainProgress), e.g.
       `rostopic echo /trainer_node/progress/excess` or rqt_plot. Ctrl-C stops after the current
       iteration with a checkpoint; launching again resumes (fresh:=true starts over). -->
  <arg name="config" default="$(find hood_cloth)/config/train/default.yaml"/>
  <arg name="output_dir" default="$(find hood_cloth)/models/default"/>
  <arg name="iterations" default="-1" doc="total iterations to reach; -1: the config's"/>
  <arg name="fresh" default="false"/>
  <!-- Data-parallel training: launch this file once per process, each with its rank, e.g. on
       two machines: `roslaunch hood_cloth train.launch world_size:=2 rank:=0 master_addr:=HOST0`
       on HOST0 and the same with rank:=1 on the other (its own roscore is fine; on one machine
       and one roscore give the second node_name:=trainer_rank1). The config's batch_size is the
       combined batch. -->
  <arg name="node_name" default="trainer_node"/>
  <arg name="world_size" default="1"/>
  <arg name="rank" default="0"/>
  <arg name="master_addr" default="127.0.0.1"/>
  <arg name="master_port" default="29500"/>
  <node pkg="hood_cloth" type="trainer_node" name="$(arg node_name)" output="screen">
    <rosparam command="load" ns="config" file="$(arg config)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="iterations" value="$(arg iterations)"/>
    <param name="fresh" value="$(arg fresh)"/>
    <param name="world_size" value="$(arg world_size)"/>
    <param name="rank" value="$(arg rank)"/>
    <param name="master_addr" value="$(arg master_addr)"/>
    <param name="master_port" value="$(arg master_port)"/>
  </node>
</launch>
