# cloth_node parameters of the rostests (see config/node/default.yaml for every key).
scene: package://hood_cloth/test/rostest/data/scene.yaml
solver: newton
body:
  input: joint_states
  urdf_param: robot_description
  tf_timeout: 0.5
time:
  lead_in_steps: 0
  max_gap: 2.0
output:
  namespace: hood_cloth
  lazy_subscribe: true
