# cloth_node with the learned step: the shipped model on the default scene, with the two step
# corrections recommended for a node that runs the network (README, the inference engine). Every
# key not given here takes default.yaml's default (that file documents them all).
#   roslaunch hood_cloth demo.launch params:=$(rospack find hood_cloth)/config/node/network.yaml
scene: package://hood_cloth/config/scenes/default.yaml
solver: network
weights: package://hood_cloth/models/default/model.safetensors
threads: -1                # the scene's solver.threads
tuning:                    # dynamic_reconfigure's start values (cfg/Cloth.cfg)
  strain_limit: 0.2        # edges the network's step stretches past 20% shortened to it
  lift_out_of_body: true   # free vertices its step leaves inside the body moved out
