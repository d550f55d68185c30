// Training and evaluation inputs built from the bundled default assets (assets/default_scene.h):
// the mannequin posed by the default motions, the garments skinned onto it for random start
// frames, and the per-sequence state a rollout step needs (garment positions, body frames at
// t-1, t, t+1, contacts). No libtorch here.
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hood_cloth/assets/default_scene.h"
#include "hood_cloth/model/graph_inputs.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/train/train_config.h"

namespace hood_cloth {

/// The default mannequin as one posable triangle mesh: every link mesh in link order, posed
/// rigidly by its link frame.
class PosableBody {
 public:
  explicit PosableBody(const assets::Mannequin& mannequin);
  /// World vertex positions (num_vertices() x 3, m) for link poses in Mannequin::links order.
  /// `out` is resized only when its size differs.
  void pose(const std::vector<Isometry>& link_poses, Points* out) const;
  /// Triangles of the merged body mesh.
  const Triangles& faces() const { return faces_; }
  /// Link index (Mannequin::links order) of every vertex.
  const std::vector<int>& vertex_link() const { return vertex_link_; }
  /// Vertices of the merged body mesh.
  int num_vertices() const { return static_cast<int>(local_.rows()); }

 private:
  Points local_;  // each vertex in its link's frame
  Triangles faces_;
  std::vector<int> vertex_link_;
};

/// How garments are posed onto the body for a start frame: linear blend skinning with weights
/// from the nearest body vertices' links (and pinned vertices' frames), then smoothed over the
/// garment so that neighbouring vertices never follow unrelated links (a skirt hem between the
/// legs follows both, not one each). Without the smoothing the default skirt reaches strains of
/// 1000% when walking.
struct SkinningOptions {
  int neighbors = 8;               ///< nearest body or pinned vertices voting for their frame
  int smoothing_iterations = 150;  ///< Jacobi iterations of neighbour averaging on the mesh
  int max_frames = 6;              ///< frames kept per vertex after smoothing
};

/// The skinning options of a training configuration (data.skinning_* keys).
SkinningOptions skinning_options(const TrainConfig& config);

/// A garment prepared for training: rest mesh, pins, linear-blend skinning weights onto the
/// frames (mannequin links, then the external frames), and its network graph.
struct TrainingGarment {
  std::string name;
  TriMesh rest;
  Material material;                ///< the asset's own material (evaluation default)
  std::vector<int> pinned;          ///< sorted
  std::vector<int> pin_frame;       ///< per pinned vertex: frame index
  Points pin_local;                 ///< per pinned vertex: position in its frame at rest (m)
  int skin_k = 0;                   ///< frames per vertex in the skinning
  std::vector<int> skin_frame;      ///< N * skin_k frame indices
  std::vector<double> skin_weight;  ///< N * skin_k weights, summing to 1 per vertex (0: unused)
  bool external_frames = false;     ///< pinned to an external frame (its motion drives it)
  GarmentGraph graph;
};

/// The default scene's mannequin, motions, external-frame motion and the requested garments.
class TrainingData {
 public:
  /// Builds the garments named in `garment_names` (assets::make_default_garments() names) with
  /// graphs of `network.num_coarse_levels` coarse levels and the given skinning. Throws
  /// TrainError naming an unknown garment or on invalid skinning options. `motions`: the
  /// mannequin's body motions (positions in its joint order, held_out set); empty: the
  /// procedural assets::make_default_motions(). Throws TrainError on a motion whose joints do
  /// not match the mannequin's.
  TrainingData(const std::vector<std::string>& garment_names, const NetworkConfig& network,
               const SkinningOptions& skinning = {}, std::vector<JointMotion> motions = {});

  /// The garments built (in the order asked for) and every default motion.
  const std::vector<TrainingGarment>& garments() const { return garments_; }
  const std::vector<JointMotion>& motions() const { return motions_; }
  /// Indices of the motions with held_out == `held_out`.
  std::vector<int> motion_indices(bool held_out) const;
  /// Frames pins and skinning refer to: the mannequin's links, then the external frames.
  const std::vector<std::string>& frame_names() const { return frame_names_; }
  /// The posable mannequin.
  const PosableBody& body() const { return body_; }
  /// The network's body-edge radius (m): the cell size of the body point grids.
  double body_edge_radius() const { return body_edge_radius_; }

  /// Number of time indices a sequence of `garment` driven by `motion` has: the external-frame
  /// motion's for garments pinned to external frames, else the body motion's.
  int sequence_length(const TrainingGarment& garment, int motion) const;
  /// World poses of every frame at time index `k` of `motion` (links from the body motion,
  /// external frames from the external-frame motion, each clamped to its last frame).
  void frame_poses(int motion, int k, std::vector<Isometry>* out) const;
  /// Body vertices for frame poses from frame_poses().
  void pose_body(const std::vector<Isometry>& frames, Points* out) const;
  /// Linear blend skinning of the rest mesh for frame poses: sum_f w_f T_f T_f,rest^-1 X, with
  /// pinned vertices placed exactly at their frames.
  void skin(const TrainingGarment& garment, const std::vector<Isometry>& frames, Points* out) const;
  /// Pinned rows of `out` (N x 3, resized when needed) set to their frames' positions.
  void pin_targets(const TrainingGarment& garment, const std::vector<Isometry>& frames,
                   Points* out) const;

 private:
  double body_edge_radius_;
  assets::Mannequin mannequin_;
  PosableBody body_;
  std::vector<JointMotion> motions_;
  FrameMotion external_;
  std::vector<std::string> frame_names_;
  std::vector<Isometry> rest_frames_, rest_inverse_;
  std::vector<TrainingGarment> garments_;
};

/// How a sequence starts.
struct SequenceStart {
  int garment = 0;
  int motion = 0;
  int frame = 0;  ///< time index of the first step's body
  Material material;
  /// First step settles: static body, zero velocity, settle_dt (method doc section 5). When
  /// false the garment starts with the skinned motion's velocity at dt.
  bool settle = true;
  double noise = 0;  ///< m, std of the Gaussian noise on the initial positions
  /// true: the frame before the start gets the same noise as the start (velocity unchanged);
  /// false: its own noise.
  bool shared_noise = false;
  /// true: HOOD's training protocol (step 0 with a static body, step 1 from rest, method doc
  /// section 5). false (evaluation): every step follows the motion, step k going from frame
  /// start + k to start + k + 1, from the start's velocity; settle must then be false, and a
  /// start at frame 0 begins at rest.
  bool training_protocol = true;
  /// With training_protocol false: the garment starts at rest (x_{t-1} = x_t, its noise shared)
  /// at any start frame, while the body keeps its motion's velocity.
  bool at_rest = false;
};

/// One garment rolled out along one motion: the state between steps and the inputs of the next
/// step (body at t-1, t, t+1, pin targets, contacts), allocated once.
class Sequence {
 public:
  /// Starts a sequence: builds the cloth model with the start's material, skins the garment at
  /// the start frame (and the frame before, for the velocity of a non-settling start) and adds
  /// noise (free vertices at t, every vertex at t-1) from `rng`. Throws TrainError when the
  /// frame leaves no room for a step, PhysicsError for an invalid material.
  Sequence(const TrainingData& data, const SequenceStart& start, const PhysicsParams& physics,
           double dt, double settle_dt, std::mt19937_64& rng);
  Sequence(const Sequence&) = delete;
  Sequence& operator=(const Sequence&) = delete;

  /// Sets up step `k` (0, 1, 2, ... in order): body frames (training protocol: step 0 static at
  /// the start frame, step 1 with zero body and garment velocity, then the motion; evaluation:
  /// the motion throughout), pin targets, dt, and the potential's contacts. Throws PhysicsError
  /// from the potential on invalid state (e.g. non-finite positions).
  void prepare_step();
  /// Ends the step with the garment's next positions (N x 3, m; pinned rows are set to their
  /// targets here).
  void finish_step(const Points& x_next);
  /// Replaces the start state (before the first prepare_step()) by given garment positions at
  /// the frame before the start and at the start (N x 3 each, m), e.g. a relaxed state from a
  /// solver's rollout of the same garment, motion and material. Throws TrainError after the
  /// first step, on a wrong size or on non-finite positions.
  void set_start_state(const Points& x_prev, const Points& x_curr);
  /// The network input of the prepared step.
  GarmentStepInput graph_input() const;
  /// The skinned garment's acceleration of the prepared step (x_{t+1} - 2 x_t + x_{t-1} of the
  /// skinned motion, m per frame^2, N x 3): the target statistics of the output normaliser, as
  /// HOOD collects them from linear-blend-skinned sequences.
  const Points& skinned_acceleration() const { return skin_accel_; }

  /// How the sequence started, its garment, cloth model and potential (prepared by
  /// prepare_step()), the inputs of the prepared step, and the state (m, s).
  const SequenceStart& start() const { return start_; }
  const TrainingGarment& garment() const { return garment_; }
  const ClothModel& cloth() const { return *cloth_; }
  const IncrementalPotential& potential() const { return *potential_; }
  IncrementalPotential& mutable_potential() { return *potential_; }
  const StepInputs& step_inputs() const { return inputs_; }
  /// The coasting step x_t + (x_t - x_{t-1}), pinned vertices at their targets (world, m;
  /// vertices x 3): the baseline of r and of the training loss. After prepare_step().
  Points coasting_step() const {
    Points x = 2.0 * x_curr() - x_prev();
    potential().apply_pins(x);
    return x;
  }
  int step() const { return step_; }  ///< steps finished
  double dt() const { return dt_step_; }
  const Points& x_prev() const { return x_prev_; }
  const Points& x_curr() const { return x_curr_; }
  const Points& body_curr() const { return body_curr_; }
  const TriangleBVH& body_bvh() const { return bvh_; }

 private:
  const TrainingData& data_;
  const TrainingGarment& garment_;
  SequenceStart start_;
  double dt_, settle_dt_, dt_step_ = 0;
  int step_ = 0;
  std::unique_ptr<ClothModel> cloth_;
  std::unique_ptr<IncrementalPotential> potential_;
  Points x_prev_, x_curr_, pin_target_;
  Points body_prev_, body_curr_, body_next_, body_normals_;
  Points skin_prev_, skin_curr_, skin_next_, skin_accel_;
  std::vector<Isometry> frames_;
  TriangleBVH bvh_;
  PointGrid grid_;
  StepInputs inputs_;
  bool prepared_ = false;
};

/// A random training material: area density and lambda uniform, mu and bending log-uniform over
/// `range` (method doc section 4).
Material sample_material(const MaterialRange& range, std::mt19937_64& rng);

}  // namespace hood_cloth
