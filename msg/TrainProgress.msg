# One iteration of the self-supervised trainer (trainer_node's ~progress topic). Energies are in
# J, averaged over the batch and the rollout's steps, at the network's prediction.
std_msgs/Header header           # stamp: wall-clock time of the report
int64 iteration                  # iterations done so far
int64 iterations_total           # the run's target
int32 rollout_steps              # curriculum: steps of each rollout
float64 learning_rate
float64 collision_weight         # J/m^3, the ramped collision stiffness
string[] term_names              # stretch, bend, gravity, inertia, collision, friction
float64[] terms                  # J, one per name
float64 total                    # J, the sum of the terms
float64 excess                   # J, total minus the potential of coasting (< 0: beats coasting)
float64 grad_norm                # global gradient norm before clipping (0 during warm-up)
bool warmup                      # still collecting normaliser statistics (no update)
int32 skipped_updates            # optimiser steps of this iteration skipped for a non-finite
                                 # gradient (the parameters kept)
float64 iterations_per_second    # over the last log window
float64 seconds                  # wall time of this iteration
