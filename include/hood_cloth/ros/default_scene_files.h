// Writes every file of the bundled default scene: the core's assets (mannequin, garments) plus the
// motions as body-motion bags.
#pragma once

#include <string>

namespace hood_cloth {

/// Writes under `data_dir` (<hood_cloth>/data for the bundled scene): mannequin/, garments/, and
/// motions/{train,held_out}/<motion>.bag (sensor_msgs/JointState on /joint_states and
/// world -> pelvis on /tf, 30 Hz) and motions/towel_grippers.bag (/tf of the grippers).
/// Deterministic. Prints one line per file. Throws Error naming a file that cannot be written.
void write_default_scene_files(const std::string& data_dir);

}  // namespace hood_cloth
