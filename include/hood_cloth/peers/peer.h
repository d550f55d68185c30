// The peers a robotics user would pick instead of hood_cloth, on the project's own scenes (issue
// 7): Bullet's soft-body cloth (btSoftBody, Debian's Bullet 3.24) and MuJoCo's composite cloth
// (Debian's MuJoCo 2.2.2). Each is built from one garment of a scene (rest mesh, material, pinned
// sets following their frames) and the scene's body (one rigid collision part per body link that
// has geometry, moved kinematically each step), stepped at the scene's dt (one body frame per
// step, with the peer's own substeps), and returns the garment's vertex positions per frame in
// the garment's vertex order. What each peer can and cannot express of the project's material,
// pins and body is in docs/peers.md.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth {

struct SceneModel;

namespace peers {

/// Thrown for a peer scene that a peer cannot be built from; what() names the peer, the garment
/// and the offending input.
class PeerError : public Error {
 public:
  using Error::Error;
};

/// A pinned set: `vertices` follow frame `frame` rigidly, at `local` in that frame.
struct PeerPin {
  std::string name;
  int frame = -1;             ///< index into the frames given to Peer::step()
  std::vector<int> vertices;  ///< garment vertex indices
  Points local;               ///< vertices.size() x 3, m, positions in the frame
};

/// One rigid collision part of the body: a closed triangle mesh in the coordinates of frame
/// `frame` (a body link).
struct PeerBodyPart {
  std::string name;
  int frame = -1;  ///< index into the frames given to Peer::step()
  TriMesh mesh;    ///< m, in the frame's coordinates
};

/// Everything a peer is built from.
struct PeerScene {
  std::string name;  ///< the garment's name, for messages
  TriMesh rest;      ///< the garment's rest mesh, world, m
  Material material;
  double thickness = 4.7e-4;  ///< m (the project's PhysicsParams::thickness)
  double gravity = 9.81;      ///< m/s^2 along -z
  double friction = 0.5;      ///< kinetic friction coefficient with the body
  double dt = 1.0 / 30.0;     ///< s, one body frame per step
  std::vector<PeerPin> pins;
  std::vector<PeerBodyPart> body;
  /// The frames' poses at the start (world), one per frame index; the garment is at `rest`.
  std::vector<Isometry> rest_frames;
};

/// A cloth simulator of another library, stepped one body frame at a time.
class Peer {
 public:
  virtual ~Peer() = default;
  /// "bullet" or "mujoco".
  virtual std::string method() const = 0;
  /// Advances the scene by one dt to the frame poses `frames` (world, one per frame index;
  /// body parts and pins move there over the step) and returns the garment's vertices (N x 3,
  /// world, m, the garment's vertex order). Throws PeerError when `frames` has the wrong size.
  virtual const Points& step(const std::vector<Isometry>& frames) = 0;
  /// The garment's vertices now.
  virtual const Points& positions() const = 0;
  /// One line on how the peer was set up (substeps, iterations, the material mapping).
  virtual std::string setup() const = 0;
  /// What the peer measured of its own model over the steps so far ("" when nothing).
  virtual std::string diagnostics() const { return ""; }
};

/// Bullet's btSoftBody cloth (classic position-based soft body in btSoftRigidDynamicsWorld).
struct BulletOptions {
  int substeps = 8;              ///< Bullet steps per scene dt (dt/8 = 1/240 s at 30 Hz)
  int position_iterations = 10;  ///< btSoftBody::Config::piterations
  /// Link stiffness kLST of the mesh edges, (0, 1]: Bullet's links are position constraints
  /// with a per-iteration stiffness fraction, not a modulus (no mapping from mu, lambda).
  double stretch_stiffness = 1.0;
  /// Velocity damping kDP, [0, 1].
  double damping = 0.001;
  /// Collision margin of the cloth and of the body's hulls, m.
  double margin = 0.004;
  /// Voxel size of Bullet's sparse signed distance field of the body parts, m.
  double sdf_voxel = 0.02;
};

/// MuJoCo's composite cloth (`<composite type="cloth">`): a rectangular grid of bodies.
struct MujocoOptions {
  int substeps = 17;           ///< MuJoCo steps per scene dt (1/30 s / 17 = 1.96 ms)
  double geom_radius = 0.004;  ///< m, the spheres at the grid nodes (contact thickness)
  double joint_damping = 1e-4;
  /// Time constant (s) of the grid's tendon equality constraints (solreffix; MuJoCo's default
  /// 0.02 lets a hanging cloth stretch tens of percent): as stiff as 2 substeps allow.
  double tendon_timeconst = 0.004;
  /// MuJoCo's constraint solver: Newton, CG or PGS. CG: on the towel the same positions as
  /// Newton to 0.1 mm after 5 frames, 3x faster.
  std::string solver = "CG";
};

/// Checks a peer scene: a non-empty mesh with finite vertices and valid triangle indices,
/// positive finite dt, pinned vertices in range with one local position each, frames in range
/// of rest_frames, non-empty body meshes. Throws PeerError naming `peer`, the garment and what
/// is wrong.
void validate(const PeerScene& scene, const std::string& peer);

std::unique_ptr<Peer> make_bullet_peer(const PeerScene& scene, const BulletOptions& options = {});
/// The grid spans the garment's rectangle with about as many nodes as it has vertices (odd
/// counts per side, so that the composite's root body is the centre node; one spacing for both
/// sides, as MuJoCo 2.2 allows). The garment's vertices are read from the grid bilinearly at their
/// rest (u, v). Throws PeerError when the garment is not a flat rectangle (MuJoCo 2.2's
/// composite cloth is a rectangular grid only), besides validate()'s checks.
std::unique_ptr<Peer> make_mujoco_peer(const PeerScene& scene, const MujocoOptions& options = {});
/// The rectangle a flat rectangular mesh spans (m, in the mesh's frame).
struct FlatRectangle {
  Vec3 centre;  ///< of the rectangle
  Vec3 u, v;    ///< unit vectors along its sides
  double length_u = 0, length_v = 0;
};
/// The smallest rectangle, in the plane of the mesh's vertices, with a side along one of the
/// directions of its first 64 triangles' edges (a filled rectangle's boundary directions are
/// among them) that holds every vertex; std::nullopt when the mesh is not a flat rectangle: fewer
/// than 4 vertices or 2 triangles, a vertex more than 1e-6 m off the plane, or a mesh area more
/// than 1% from the rectangle's.
std::optional<FlatRectangle> fit_flat_rectangle(const TriMesh& mesh);
/// Throws PeerError naming `peer` and the garment when Peer::step() got `given` frame poses
/// for a scene of `expected` frames.
void check_step_frames(const std::string& peer, const PeerScene& scene, size_t given,
                       size_t expected);

/// fit_flat_rectangle(mesh).has_value(): what make_mujoco_peer() accepts.
bool is_flat_rectangle(const TriMesh& mesh);

/// Garment `garment` of a scene as a peer scene: its rest mesh, material, pins (frames indexed
/// like SceneModel::frame_names), the scene's physics (thickness, gravity, friction) and dt,
/// and one body part per body link with geometry (its triangles from the URDF body's merged
/// mesh, in the link's frame). Mesh-sequence bodies (no links) are not supported: throws
/// PeerError. Throws Error on a garment index out of range.
PeerScene peer_scene(const SceneModel& model, int garment);

}  // namespace peers
}  // namespace hood_cloth
