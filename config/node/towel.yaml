# cloth_node on the towel scene: no body; the grippers' transforms on /tf drive it.
scene: package://hood_cloth/config/scenes/towel.yaml
solver: newton
body:
  input: tf
  trigger_frame: gripper_left
  tf_timeout: 0.05
output:
  namespace: hood_cloth
