// The default mannequin: an adult humanoid (1.71 m standing) made of smooth convex link solids,
// its kinematic tree, and its URDF. Frames follow REP-103 (x forward, y left, z up); metres,
// radians, kilograms.
//
// Kinematics. Root link `pelvis`; its world pose comes from a transform (world -> pelvis), at rest
// `Mannequin::rest_root` = (0, 0, 0.95) with no rotation, which puts the soles on z = 0. Every
// joint is revolute. Multi-axis joints are chains of single-axis joints through massless,
// geometry-free links named after the joint (`<joint>_link`). q = 0 is the rest pose the garments
// are designed around: standing upright, arms in an A-pose (30 degrees out from the body's sides,
// built into the shoulder joint origins), palms facing the thighs. At q = 0 every link frame is
// aligned with the pelvis except the arm links, which are rolled 30 degrees about x.
//
// Links with geometry (17): pelvis, abdomen, chest, neck, head, {left,right}_upper_arm,
// {left,right}_forearm, {left,right}_hand, {left,right}_thigh, {left,right}_shin,
// {left,right}_foot.
//
// Joints (33), parent -> child, and what a positive angle does (s = left or right):
//   lumbar_flexion     pelvis -> ... abdomen     bends the upper body forward
//   lumbar_lateral                               bends the upper body to the left (+y)
//   lumbar_twist                                 turns the upper body to the left
//   thoracic_flexion   abdomen -> ... chest      bends the chest forward
//   thoracic_twist                               turns the chest to the left
//   neck_flexion       chest -> ... neck         bends the neck forward
//   neck_lateral                                 tilts the neck to the left
//   neck_twist                                   turns the head to the left
//   head_flexion       neck -> head              nods the head forward
//   s_shoulder_abduction  chest -> ... s_upper_arm   raises the arm sideways (from the A-pose)
//   s_shoulder_flexion                           swings the arm forward
//   s_shoulder_rotation                          rotates the arm outwards (external rotation)
//   s_elbow_flexion    s_upper_arm -> s_forearm  bends the elbow
//   s_wrist_flexion    s_forearm -> ... s_hand   bends the hand towards the palm
//   s_wrist_deviation                            bends the hand towards the thumb (forward)
//   s_hip_flexion      pelvis -> ... s_thigh     swings the thigh forward
//   s_hip_abduction                              spreads the leg outwards
//   s_hip_rotation                               rotates the leg outwards (toes out)
//   s_knee_flexion     s_thigh -> s_shin         bends the knee
//   s_ankle_flexion    s_shin -> ... s_foot      raises the toes (dorsiflexion)
//   s_ankle_inversion                            turns the sole inwards
// Within a chain the joints are in the order listed (e.g. lumbar_flexion, then lumbar_lateral,
// then lumbar_twist nearest the child).
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/assets/shapes.h"
#include "hood_cloth/core/types.h"

namespace hood_cloth::assets {

/// Where write_mannequin() puts the meshes, as the URDF refers to them by default.
inline constexpr const char* kMannequinMeshUri = "package://hood_cloth/data/mannequin/meshes/";

/// One link of the mannequin.
struct MannequinLink {
  std::string name;
  bool has_geometry = false;  ///< false: a massless link between two axes of a joint chain
  CapsuleShape shape;         ///< the link's solid, in the link frame (has_geometry only)
  double edge_length = 0;     ///< m, tessellation of `shape`
};

/// One revolute joint: child frame = parent frame * origin * rotation(q about axis).
struct MannequinJoint {
  std::string name;
  std::string parent, child;               ///< link names
  Isometry origin = Isometry::Identity();  ///< joint frame in the parent link frame at q = 0
  Vec3 axis = Vec3::UnitX();               ///< unit rotation axis in the joint frame
  double lower = 0, upper = 0;             ///< rad
  double velocity_limit = 0;               ///< rad/s
  double effort_limit = 0;                 ///< N m (required by URDF; not used by hood_cloth)
  std::string positive;                    ///< what a positive angle does, for documentation
};

/// The mannequin's kinematic tree. links[0] is the root (pelvis); joints[i] moves links[i + 1],
/// whose parent comes earlier in `links`.
struct Mannequin {
  std::string name = "hood_mannequin";
  std::vector<MannequinLink> links;
  std::vector<MannequinJoint> joints;
  Isometry rest_root = Isometry::Identity();  ///< world -> pelvis in the rest pose (q = 0)
  double density = 1000.0;                    ///< kg/m^3 of the link solids, for the inertials

  /// Index into `links` of the link called `name`, or -1.
  int link_index(const std::string& name) const;
  /// Index into `joints` (and q) of the joint called `name`, or -1.
  int joint_index(const std::string& name) const;
  /// Joint names in `joints` order (the order of q).
  std::vector<std::string> joint_names() const;
  /// World poses of all links (in `links` order) for joint angles q (rad, joints order) and the
  /// pelvis pose `root` (world -> pelvis). Throws Error when q has the wrong size.
  std::vector<Isometry> link_poses(const Eigen::VectorXd& q, const Isometry& root) const;
};

/// The default mannequin described at the top of this file. Deterministic.
Mannequin make_mannequin();

/// Triangle mesh of every link in its own frame (`links` order); empty meshes for massless
/// links. Closed, outward-oriented, 200-800 vertices per link.
std::vector<TriMesh> mannequin_link_meshes(const Mannequin& mannequin);

/// The URDF XML of `mannequin`: visual and collision geometry are the link meshes, found at
/// `mesh_uri_prefix` + `<link>.stl`; inertials from the meshes at `density`; massless links
/// carry no inertial. `meshes` as returned by mannequin_link_meshes(). Throws Error when the
/// meshes do not match the links.
std::string mannequin_urdf(const Mannequin& mannequin, const std::vector<TriMesh>& meshes,
                           const std::string& mesh_uri_prefix = kMannequinMeshUri);

/// Writes the default mannequin: `out_dir`/mannequin.urdf and `out_dir`/meshes/<link>.stl
/// (folders created as needed). The URDF refers to the meshes as `mesh_uri_prefix` +
/// `<link>.stl`; the default expects out_dir to be <hood_cloth>/data/mannequin. Throws Error
/// (MeshError for the meshes) naming the file that cannot be written.
void write_mannequin(const std::string& out_dir,
                     const std::string& mesh_uri_prefix = kMannequinMeshUri);

}  // namespace hood_cloth::assets
