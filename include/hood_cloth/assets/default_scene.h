// The bundled default scene, generated deterministically by the project's own code: the
// mannequin URDF and meshes (mannequin.h), four garments designed around the mannequin's rest
// pose, seven body motions and a gripper motion for the towel. Frames: REP-103 world (z up);
// metres, seconds, radians.
//
// Rest configuration (what the garments' rest meshes and pin offsets refer to): mannequin at
// q = 0 (upright, arms in a 30 degree A-pose) with the pelvis at Mannequin::rest_root
// (0, 0, 0.95); grippers at gripper_rest_poses(). Every motion starts (and ends) in it.
//
// Garments (each simulated on its own; they are not designed to be layered):
//   skirt     A-line skirt, waist 1.00 m to hem 0.52 m; pins "waistband" (top ring) -> pelvis
//   tube_top  sleeveless tube from under the arms (1.27 m) to the hips (0.95 m);
//             pins "top_hem" (top ring) -> chest
//   cape      cape behind the back from the shoulders (1.41 m) to below the knees (0.55 m);
//             pins "shoulders" (top row) -> chest
//   towel     0.5 m square hanging in the plane x = 1 m in front of the mannequin, top corners
//             held by the grippers: pins "left_corner" -> gripper_left,
//             "right_corner" -> gripper_right
//
// Motions at 30 Hz (joint_names = every mannequin joint, in Mannequin::joints order):
//   training: walk_in_place (12 s), arm_raises (10 s), torso_twist (10 s), bow (8 s),
//             side_stretch (10 s)
//   held out: jumping_jacks (10 s), fast_swing (6 s; faster than anything in training)
// Gripper motion: towel_wave_shake (12 s): a travelling wave along the towel's top edge, then a
// fast shake.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/body/motion.h"
#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth::assets {

/// Garment vertices that follow a frame rigidly: their offsets in that frame are taken in the
/// rest configuration.
struct PinSet {
  std::string name;
  std::string frame;          ///< a mannequin link or an external frame (gripper_left/right)
  std::vector<int> vertices;  ///< sorted, unique indices into GarmentAsset::rest
};

/// One garment: rest mesh (world frame, rest configuration), pinned sets and material.
struct GarmentAsset {
  std::string name;
  std::string description;
  TriMesh rest;  ///< open, manifold, consistently oriented (normals away from the body)
  std::vector<PinSet> pins;
  Material material;  ///< within HOOD's training ranges (MaterialRange)
};

/// Names of the external frames holding the towel.
inline constexpr const char* kGripperLeft = "gripper_left";
inline constexpr const char* kGripperRight = "gripper_right";

/// World poses of the external frames in the rest configuration: gripper_left at
/// (1.0, 0.25, 1.3), gripper_right at (1.0, -0.25, 1.3), both unrotated (axes of the world),
/// each at a top corner of the towel.
std::vector<std::pair<std::string, Isometry>> gripper_rest_poses();

/// The four default garments (skirt, tube_top, cape, towel), built around make_mannequin() at
/// rest: tubes follow the body's sections with about 1 cm clearance, then flare. Deterministic.
std::vector<GarmentAsset> make_default_garments();

/// Writes `out_dir`/<name>.obj (the rest mesh) and `out_dir`/<name>.yaml, a garment file as
/// SceneConfig reads it (keys name, mesh, material, pins; the mesh path relative to the YAML),
/// with the description as a comment. Creates out_dir as needed. Throws Error (MeshError for the
/// mesh) naming the file that cannot be written.
void write_garment(const GarmentAsset& garment, const std::string& out_dir);

/// The body motions listed at the top of this file: 30 Hz, joint_names in Mannequin::joints
/// order, times from 0, root poses world -> pelvis. Each starts and ends at rest (q = 0,
/// root = rest_root) with zero velocity and acceleration (C2 easing), stays within the joint
/// limits and velocity limits, and keeps the feet on the floor (z = 0) except during jumps.
/// Throws Error if a motion breaks the limits (a defect of this generator, never of input).
std::vector<JointMotion> make_default_motions();

/// The towel's gripper motion (frames gripper_left, gripper_right; 30 Hz): starts and ends at
/// gripper_rest_poses(), never farther apart than at rest (the towel's top edge is not
/// stretched by the grippers).
FrameMotion make_gripper_motion();

/// Writes the default scene's files under `data_dir` (<hood_cloth>/data for the bundled one):
/// mannequin/ (write_mannequin) and garments/ (write_garment for each garment). Motions are
/// data in code (make_default_motions); the ROS layer writes them as bags. Throws as those do.
void write_default_scene(const std::string& data_dir);

}  // namespace hood_cloth::assets
