# The default scene: the skirt on the mannequin walking in place, Newton reference solver.
name: default
dt: 0.0333333333333333
body:
  type: urdf
  urdf: package://hood_cloth/data/mannequin/mannequin.urdf
  motion: package://hood_cloth/data/motions/train/walk_in_place.bag
  root_frame: pelvis
  world_frame: world
  rest_root: {xyz: [0, 0, 0.95], rpy: [0, 0, 0]}
garments:
  - file: package://hood_cloth/data/garments/skirt.yaml
solver: {type: newton, max_iterations: 50, relative_tolerance: 1.0e-6}
# (contact_rounds: 6 is the default: a step whose solution is inside a body face the cloth was
# not held against, as where a shin swings up into a hem within one step, is solved again with
# that face's contact; 0 keeps the method's contacts, the nearest body face at t)
# (max_substeps: 8, substep_strain: 0.1 are the defaults: a step in which an edge's stretch
# grows by more than 10%, as where a hand flings the cloth, is solved again as 2, 4 or 8
# substeps with the body interpolated between its frames; max_substeps: 1 turns that off)
# (a pin set's target that its rigid offset carries inside the body, as the abdomen flexing into
# the waistband, is lifted onto the body's surface; `outside_body: false` on the pin set in the
# garment file keeps the rigid offset)
# The trained network instead (or hood_sim --solver network --weights MODEL):
# solver: {type: network, weights: package://hood_cloth/models/default/model.safetensors, threads: 1}
# (add report_energy: false to skip the potential's energy and gradient at each prediction, a
# report-only cost; the fallback guard still runs Newton's step when it must)
# (add precision: bfloat16 for the engine's BF16 kernels where the CPU has AVX512_BF16: about
# 1.5x faster at HOOD's size, accelerations within ~1.5e-2 of float32's; README, inference engine)
# (add refine_iterations: N to run N Newton iterations from the network's step on the same
# potential, the network as Newton's initial guess: each costs about one reference iteration;
# and refine_contact_rounds: R to refresh the contacts after them as contact_rounds does for
# Newton, N more iterations per round that adds contacts: none where nothing is inside the body)
# (add line_search: true to move the network's step along the segment from coasting to the
# lowest incremental potential of a few trials, one gradient and 2 - 5 energy values, before any
# refinement: the step then never ends above both coasting and the network's own step)
# (add smoothing_iterations: K to run K iterations of Jacobi-preconditioned conjugate gradients
# on the same potential from the network's (line-searched) step, a rigid translation and a
# preconditioned step each, a few gradients and no factorization: they remove the stiff part of
# its error and its drift; README, the inference engine)
# (add lift_out_of_body: true to move each free vertex the network's step leaves inside the body
# out along its nearest face's normal to physics collision_eps outside it, after the line search
# and before any refinement: an inelastic contact response, one nearest-face query per vertex;
# and strain_limit: 0.2 to shorten every edge stretched past 20% before the lift, up to
# strain_limit_iterations: 50 sweeps: together they keep the shipped model within the fallback
# guard's bounds in 29 of the stress suite's 40 conditions instead of 13; README, stress suite)
# Optional, defaults shown (sim/scene_config.h): the rest switch (both solvers) holds a still
# garment with no solver run until its pins or the body near it move; the fallback guard
# (network solver) replaces a network step that is not finite, overstretched or deep in the
# body with Newton's step of the same state.
# rest: {enabled: true, still_steps: 15, body_speed: 1.0e-4, garment_speed: 5.0e-4, wake_distance: 0.05}
# fallback: {enabled: true, max_edge_strain: 1.0, max_penetration: 0.02}
