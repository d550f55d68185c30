// The trainer's body motions from bags: the mannequin's joint-state bags (as hood_make_scene and
// hood_bvh_to_bag write them) read into JointMotion in the mannequin's joint order.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/body/motion.h"

namespace hood_cloth {

/// Reads every bag of `train` (held_out = false) and then of `held_out` (held_out = true):
/// sensor_msgs/JointState on /joint_states and world -> pelvis on /tf, positions reordered to the
/// mannequin's joints (assets::make_mannequin()), times from each bag's first frame. Entries are
/// package:// URIs (hood_cloth: the package holding `config_path` first), absolute paths,
/// or paths relative to the folder of `config_path` (the file that lists them); each motion is
/// named after its file (stem). Throws ResourceError naming an entry that does not resolve,
/// BagError naming a bag that cannot be read or lacks one of the mannequin's joints.
std::vector<JointMotion> read_training_motions(const std::vector<std::string>& train,
                                               const std::vector<std::string>& held_out,
                                               const std::string& config_path);

}  // namespace hood_cloth
