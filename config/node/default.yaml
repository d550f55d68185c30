# cloth_node start-up parameters (private namespace). Every key is optional except `scene`;
# unknown keys are an error. Run-time knobs (material, physics, Newton) are dynamic_reconfigure
# parameters in ~tuning (cfg/Cloth.cfg).
scene: package://hood_cloth/config/scenes/default.yaml  # path or package:// URI
solver: newton             # newton (exact implicit reference) | network (trained HOOD) | "" (scene's)
weights: ""                # network: the .safetensors model, path or package:// URI ("" = the
                           # scene's solver.weights); checked at start-up
threads: -1                # network: engine threads (0 = one per core, -1 = the scene's solver.threads)
# tuning:                  # dynamic_reconfigure's start values (cfg/Cloth.cfg; unknown knobs and
#                          # values out of range are an error), e.g. for the network:
#   strain_limit: 0.2      #   edges its step stretches past 20% shortened to it (0 = off)
#   lift_out_of_body: true #   free vertices its step leaves inside the body moved out

body:
  input: auto              # auto (from the scene's body type) | joint_states | body_mesh | tf
  urdf_param: robot_description  # joint_states: the URDF; "" = the scene's body.urdf file
  joint_states_topic: ""   # "" = the scene's body.joint_states_topic (/joint_states)
  mesh_topic: body_mesh    # body_mesh: hood_cloth/BodyMesh
  world_frame: ""          # "" = the scene's body.world_frame
  root_frame: ""           # "" = the scene's body.root_frame, else the URDF root link
  trigger_frame: ""        # tf: each transform of this frame is a body frame ("" = first frame)
  tf_timeout: 0.05         # s to wait for a transform at a body frame's stamp (wall clock)
  queue_size: 1            # body input queue: the latest frame only (a slow node skips frames)

time:
  step_tolerance: 0.25     # fraction of dt: stamp jitter absorbed on the step grid
  max_gap: 0.5             # s; a longer pause of the body input restarts from rest
  lead_in_steps: 0         # steps from the rest configuration to the first body frame
  max_failures: 3          # failed steps in a row (last good state published) before a reset
  max_steps_per_frame: 10  # a node slower than real time compresses the motion into this many

output:
  namespace: hood_cloth    # <namespace>/<garment>/{marker,mesh,points}
  marker: true             # visualization_msgs/Marker TRIANGLE_LIST coloured by strain
  mesh: true               # hood_cloth/GarmentMesh
  points: true             # sensor_msgs/PointCloud2 with normals
  strain_color_max: 0.1    # strain drawn red (0.1 = 10 %)
  lazy_subscribe: true     # read the body input only while some output has readers
