// The simulation of a scene, step by step: an immutable SceneModel, a mutable SceneState, and
// step(model, state, next body frame). The same step serves the node, the offline command, the
// evaluation and the benchmarks.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/body/motion.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {

/// A pin set resolved against the scene: the frame it follows and the vertices' offsets in it.
struct PinSet {
  std::string name;
  int frame = -1;  ///< index into SceneModel::frame_names
  std::vector<int> vertices;
  Points local;  ///< vertices.size() x 3, positions in the frame at rest (m)
};

struct GarmentModel {
  std::string name;
  ClothModel cloth;
  std::vector<PinSet> pins;
};

/// Everything about a scene that does not change during a run.
struct SceneModel {
  SceneConfig config;
  std::optional<BodyModel> body;                  ///< URDF bodies only
  std::optional<BodyMeshSequence> body_sequence;  ///< mesh-sequence bodies only
  Triangles body_faces;  ///< faces of the body mesh (URDF or mesh sequence)
  Points body_rest;      ///< the body in the rest configuration (world, m)
  std::vector<GarmentModel> garments;
  /// Frames pins may follow: first the body links (same order as body->link_names()), then the
  /// scene's external frames.
  std::vector<std::string> frame_names;
  int num_body_links = 0;

  /// Loads meshes and URDF, builds the cloth models and resolves the pins. Throws Error.
  static SceneModel build(const SceneConfig& config);
  /// Index of a frame in frame_names, or -1.
  int frame_index(const std::string& name) const;
};

/// The body and pin frames at one instant (world frame).
struct BodyFrame {
  double time = 0;               ///< s (the input stamp)
  Points body;                   ///< posed body vertices, m; empty when the scene has none
  std::vector<Isometry> frames;  ///< one per SceneModel::frame_names
};

/// Builds the rest configuration's BodyFrame (body at rest, frames at their rest poses).
BodyFrame rest_frame(const SceneModel& model);
/// Poses a URDF body with joint positions `q` (in the body's joint order) and root pose; the
/// external frames are taken from `external` (one per SceneConfig::frames; empty: rest poses).
void pose_body_frame(const SceneModel& model, const Eigen::VectorXd& q, const Isometry& root,
                     const std::vector<Isometry>& external, double time, BodyFrame& out);

/// Per-garment result of one step.
struct GarmentStepReport {
  NewtonReport newton;
  double max_penetration = 0;  ///< m, deepest garment vertex inside the body (>= 0)
  double max_edge_strain = 0;  ///< max |l/l_rest - 1| over mesh edges
  bool finite = true;
};

/// What changes during a run.
struct SceneState {
  double time = 0;
  int frame = 0;                       ///< steps taken
  BodyFrame body;                      ///< the current body frame
  std::vector<Points> x_prev, x_curr;  ///< per garment, m
  std::vector<GarmentStepReport> last_reports;
};

/// Owns the per-garment solvers and scratch buffers (allocated once).
class Simulator {
 public:
  explicit Simulator(const SceneModel& model);
  /// Garments at rest, body in its rest configuration, zero velocity.
  void reset(SceneState& state) const;
  /// Advances every garment by one implicit step from state.body to `next` (next.time - state
  /// time is the step's dt when positive, else the scene's dt). Throws Error on size mismatch.
  void step(SceneState& state, const BodyFrame& next);
  const SceneModel& model() const { return model_; }

 private:
  const SceneModel& model_;
  struct GarmentWork {
    std::unique_ptr<IncrementalPotential> potential;
    NewtonSolver solver;
    Points x_next, pin_targets;
  };
  std::vector<GarmentWork> work_;
  TriangleBVH bvh_curr_, bvh_next_;  // body at t and at t+1; swapped after each step
  bool bvh_built_ = false;
};

/// Measures of a garment configuration against the body and its rest shape.
double max_edge_strain(const ClothModel& cloth, const Points& x);
/// Deepest penetration (m, >= 0) of garment vertices into the body, via nearest face normals.
double max_penetration(const Points& x, const TriangleBVH& body_bvh, double search_radius);

}  // namespace hood_cloth
