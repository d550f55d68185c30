<launch>
  <!-- Self-supervised training with trainer_node: the training YAML is loaded as the node's
       ~config parameters; progress on /trainer_node/progress (hood_cloth/TrainProgress), e.g.
       `rostopic echo /trainer_node/progress/excess` or rqt_plot. Ctrl-C stops after the current
       iteration with a checkpoint; launching again resumes (fresh:=true starts over). -->
  <arg name="config" default="$(find hood_cloth)/config/train/default.yaml"/>
  <arg name="output_dir" default="$(find hood_cloth)/models/default"/>
  <arg name="iterations" default="-1" doc="total iterations to reach; -1: the config's"/>
  <arg name="fresh" default="false"/>
  <node pkg="hood_cloth" type="trainer_node" name="trainer_node" output="screen">
    <rosparam command="load" ns="config" file="$(arg config)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="iterations" value="$(arg iterations)"/>
    <param name="fresh" value="$(arg fresh)"/>
  </node>
</launch>
