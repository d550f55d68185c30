// The simulation of a scene, step by step: an immutable SceneModel, a mutable SceneState, and
// step(model, state, next body frame). The same step serves the node, the offline command, the
// evaluation and the benchmarks. Two solvers (the scene's solver.type): "newton", the exact
// implicit step (Newton on the incremental potential), and "network", a trained HOOD network
// run by the float32 InferenceEngine (no libtorch), all garments of a step in one batch.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/body/motion.h"
#include "hood_cloth/model/graph_inputs.h"
#include "hood_cloth/model/model_file.h"
#include "hood_cloth/physics/jacobi_pcg.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/physics/segment_search.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {

class InferenceEngine;

/// A pin set resolved against the scene: the frame it follows and the vertices' offsets in it.
struct PinSet {
  std::string name;
  int frame = -1;  ///< index into SceneModel::frame_names
  std::vector<int> vertices;
  Points local;              ///< vertices.size() x 3, positions in the frame at rest (m)
  bool outside_body = true;  ///< PinSetConfig::outside_body
};

struct GarmentModel {
  std::string name;
  ClothModel cloth;
  std::vector<PinSet> pins;
  /// The network's graph of the garment (rest mesh, pinned vertices, the model's coarse
  /// levels); network solver only (empty for Newton). Rebuild it with build_garment_graph()
  /// after changing the pins.
  GarmentGraph graph;
};

/// Everything about a scene that does not change during a run.
struct SceneModel {
  SceneConfig config;
  std::optional<BodyModel> body;                  ///< URDF bodies only
  std::optional<BodyMeshSequence> body_sequence;  ///< mesh-sequence bodies only
  Triangles body_faces;  ///< faces of the body mesh (URDF or mesh sequence)
  Points body_rest;      ///< the body in the rest configuration (world, m)
  std::vector<GarmentModel> garments;
  /// The trained network of the network solver (read from config.network.weights); null for
  /// Newton. Shared: copies of the model share the (immutable) weights.
  std::shared_ptr<const ModelData> network;
  /// Frames pins may follow: first the body links (same order as body->link_names()), then the
  /// scene's external frames.
  std::vector<std::string> frame_names;
  int num_body_links = 0;

  /// Loads meshes and URDF, builds the cloth models and resolves the pins; for the network
  /// solver also reads the model (config.network.weights) and builds every garment's graph.
  /// Throws Error; SceneError naming the scene file and `solver.weights` with the model file's
  /// problem (ModelError / SafetensorsError message) when the model cannot be read, its
  /// normalisers are not frozen, or a garment graph does not fit it.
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

/// Rebuilds garment `garment`'s network graph from its cloth model (rest mesh, pinned vertices)
/// with the network's coarse levels; does nothing without a network. Call after changing the
/// garment's pins. Throws SceneError naming the garment when the graph cannot be built, Error on
/// an index out of range.
void build_garment_graph(SceneModel& model, int garment);

/// The body and frames at fraction `s` (in [0, 1]) of the way from `a` to `b` (two frames of
/// `model`'s scene), into `out`: time linear; frame poses slerped (rotation) and linear
/// (translation); a URDF body's vertices carried rigidly by their link's interpolated pose (the
/// first num_body_links frames), a body given as meshes linear per vertex. No allocation once
/// `out` has the sizes. Throws Error when `a` and `b` differ in their sizes.
void interpolate_body_frame(const SceneModel& model, const BodyFrame& a, const BodyFrame& b,
                            double s, BodyFrame& out);

/// Builds the rest configuration's BodyFrame (body at rest, frames at their rest poses).
BodyFrame rest_frame(const SceneModel& model);
/// Poses a URDF body with joint positions `q` (in the body's joint order) and root pose; the
/// external frames are taken from `external` (one per SceneConfig::frames; empty: rest poses).
void pose_body_frame(const SceneModel& model, const Eigen::VectorXd& q, const Isometry& root,
                     const std::vector<Isometry>& external, double time, BodyFrame& out);

/// Per-garment result of one step.
struct GarmentStepReport {
  /// Newton: the solve's report. Network: energy (IncrementalPotential terms at the prediction,
  /// J), gradient_norm (J/m, free DOFs: how far the prediction is from the implicit step's
  /// optimum), seconds (wall time of the step's batched prediction, shared by its garments) and
  /// converged (true); iterations 0. With network.line_search, energy and gradient at the
  /// searched step, seconds the prediction's and the garment's search. With
  /// network.refine_iterations, the report of those Newton iterations from the network's step
  /// (energy and gradient at the refined step; seconds the prediction's, the search's and
  /// theirs; converged true: they stop at the count by design). With
  /// network.report_energy false and no refinement, energy and gradient_norm are not computed
  /// (energy_reported false) unless the fallback ran Newton's step.
  NewtonReport newton;
  bool energy_reported = true;  ///< newton.energy and newton.gradient_norm hold this step's values
  double max_penetration = 0;   ///< m, deepest garment vertex inside the body (>= 0)
  /// m, the same over the free vertices: what a solver can change (the fallback guard's bound
  /// is on it); above max_penetration's only where a pin's target is inside the body.
  double max_free_penetration = 0;
  int inside_vertices = 0;  ///< garment vertices inside the body (count_inside())
  /// Pinned vertices whose rigid target was inside the body this step and was lifted out of it
  /// (PinSetConfig::outside_body), and the longest such lift (m).
  int pins_lifted = 0;
  double max_pin_lift = 0;
  /// Network solver with network.lift_out_of_body: the free vertices its step left inside the
  /// body at t+1 and lifted out of it, and the longest such lift (m); 0 otherwise.
  int free_lifted = 0;
  double max_free_lift = 0;
  /// Network solver with network.strain_limit: the edges over the bound in the network's step
  /// (shortened to it), and that step's largest stretch before the correction; 0 otherwise.
  int strain_limited_edges = 0;
  double stretch_before_limit = 0;
  /// Newton solver: the substeps the step was solved in (SubstepConfig; 1: one implicit step).
  /// newton then holds the last substep's residuals and energy (at its dt / substeps) and the
  /// counts and time of every solve the step took, the first whole step's included.
  int substeps = 1;
  double max_edge_strain = 0;  ///< max |l/l_rest - 1| over mesh edges
  /// The two sides of it: max (l/l_rest - 1) and max (1 - l/l_rest), both >= 0. Stretch is what a
  /// cloth resists; compression is mostly buckling folds at the scale of the mesh.
  double max_edge_stretch = 0, max_edge_compression = 0;
  /// Where (for reports): the edge_strain() edges of max_edge_stretch and max_edge_compression
  /// and the vertex of max_penetration, -1 when none.
  int stretch_edge = -1, compression_edge = -1, deepest_vertex = -1;
  bool finite = true;
  /// The rest switch held the garment this step (no solver ran; the other fields are the last
  /// solved step's).
  bool asleep = false;
  /// The network's step broke a config.fallback bound (fallback_reason says which) and
  /// Newton's step replaced it (newton is then Newton's report), or, when Newton failed too,
  /// the garment held its state.
  bool fallback = false;
  const char* fallback_reason = "";  ///< static text: "non-finite", "edge strain", "penetration"
};

/// What changes during a run.
struct SceneState {
  double time = 0;
  int frame = 0;                       ///< steps taken
  BodyFrame body;                      ///< the current body frame
  Points body_prev;                    ///< the body at the previous step (world, m)
  std::vector<Points> x_prev, x_curr;  ///< per garment, m
  std::vector<GarmentStepReport> last_reports;
  /// Per garment, consecutive steps with its body neighbourhood, pins and free vertices still
  /// (rest switch).
  std::vector<int> still_steps;
  /// Per garment, m: how far the body near it moved (summed per step) while it slept.
  std::vector<double> body_drift;
  /// Per garment, steps whose network prediction the fallback replaced, since reset().
  std::vector<std::int64_t> fallback_steps;
};

/// Owns the per-garment solvers and scratch buffers (allocated once; with the network solver
/// also the InferenceEngine, whose workspace grows on the first step and is then reused).
class Simulator {
 public:
  /// Holds a reference to `model` (which must outlive it). With the network solver, starts an
  /// InferenceEngine on model.network (config.network.threads). Throws SceneError naming
  /// solver.weights when the engine rejects the model; PhysicsError on invalid physics.
  explicit Simulator(const SceneModel& model);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;
  /// Garments at rest, body in its rest configuration (at t and t-1), zero velocity.
  void reset(SceneState& state) const;
  /// Advances every garment by one step of the scene's config.dt (s) from state.body to `next`
  /// (next.time is only recorded as the new state.time): Newton's implicit step per garment, or
  /// the network's prediction for all awake garments in one batch (x_{t-1}, x_t, pin targets at
  /// t+1, lumped masses, materials, dt, the body at t-1, t, t+1). With config.rest.enabled, a
  /// garment whose pins and nearby body vertices moved less than rest.body_speed and whose free
  /// vertices moved less than rest.garment_speed per step, for rest.still_steps steps in a row,
  /// is held in place at zero velocity (asleep) until its pins leave the held state by
  /// rest.body_speed or the body near it has moved that far in all since it fell asleep.
  /// Fills state.last_reports.
  /// Throws Error on a frame-count or body-size mismatch; ModelError when the network rejects
  /// the inputs.
  void step(SceneState& state, const BodyFrame& next);
  const SceneModel& model() const { return model_; }
  /// The body surface at the state's time after the last step() (world, m; faces as
  /// model().body_faces); null before the first step and in scenes with no body.
  const TriangleBVH* body_bvh() const { return bvh_built_ ? &bvh_curr_ : nullptr; }
  /// The network solver's engine (its statistics); null with the Newton solver.
  const InferenceEngine* engine() const { return engine_.get(); }

 private:
  const SceneModel& model_;
  struct GarmentWork {
    std::unique_ptr<IncrementalPotential> potential;
    NewtonSolver solver;
    NewtonSolver refine;  // network solver: config.network.refine_iterations from its step
    JacobiPcg smoother;   // network solver: config.network.smoothing_iterations (its buffers)
    StepInputs inputs;    // of the current step (the potential points into them)
    Points x_next, pin_targets;
    Points coasting;                      // network solver with line_search: the search's start
    Points sub_prev, sub_curr, sub_pins;  // substeps (SubstepConfig)
  };
  std::vector<GarmentWork> work_;
  TriangleBVH bvh_curr_, bvh_next_;  // body at t and at t+1; swapped after each step
  bool bvh_built_ = false;
  // Network solver: the engine, its inputs and outputs, the body's normals and point grid at t.
  std::unique_ptr<InferenceEngine> engine_;
  std::vector<GarmentStepInput> net_inputs_;
  std::vector<Points> net_out_;
  Points body_normals_;
  PointGrid body_grid_;
  bool grid_built_ = false;
  Eigen::VectorXd gradient_;
  SegmentSearch segment_search_;  // network.line_search
  std::vector<char> awake_;       // per garment, this step
  std::vector<char> prepared_;    // per garment: its potential is prepared for this step
  // Substeps: the body between t and t+1 and its surface at a substep's ends.
  BodyFrame sub_from_, sub_to_;
  TriangleBVH sub_bvh_from_, sub_bvh_to_;
  bool sub_bvh_built_ = false;
  void predict_network(SceneState& state, const BodyFrame& next, bool has_body);
  // Targets (N x 3, m; x_curr's rows where unpinned) of garment `garment`'s pins at the frame
  // poses `frames`, lifted out of `body_bvh` where their pin set says so (null: no body);
  // counts the lifts in *report when given.
  void set_pin_targets(size_t garment, const Points& x_curr, const std::vector<Isometry>& frames,
                       const TriangleBVH* body_bvh, Points& targets,
                       GarmentStepReport* report) const;
  // Newton's step of garment g from `state` to `next` as n substeps of dt / n (SubstepConfig),
  // into work_[g].x_next, with work_[g].sub_prev at the start of the last substep; *report as
  // GarmentStepReport::substeps says. Returns the largest max_stretch_growth() of one substep.
  double solve_in_substeps(const SceneState& state, const BodyFrame& next, size_t g, int n,
                           NewtonReport* report);
  // Pins within rest.body_speed of the held state and the body near the garment moving less
  // than that from t to t+1 (its largest displacement there, m, in *body_move).
  bool inputs_still(const SceneState& state, const BodyFrame& next, int garment,
                    double* body_move) const;
};

/// Measures of a garment configuration against the body and its rest shape.
struct EdgeStrain {
  double stretch = 0;      ///< max (l / l_rest - 1) over mesh edges, >= 0
  double compression = 0;  ///< max (1 - l / l_rest) over mesh edges, >= 0
  /// Where: the index in cloth.topology.edges of the most stretched and the most compressed
  /// edge; -1 when no edge is (all at rest length or shorter, resp. longer).
  int stretch_edge = -1, compression_edge = -1;
  double max() const { return stretch > compression ? stretch : compression; }
};
/// Edge strain of positions x (V x 3, m) against the cloth's rest edge lengths; edges of zero
/// rest length are skipped.
EdgeStrain edge_strain(const ClothModel& cloth, const Points& x);
/// edge_strain(cloth, x).max(): max |l/l_rest - 1| over mesh edges.
double max_edge_strain(const ClothModel& cloth, const Points& x);
/// Largest growth of an edge's stretch from `from` to `to` (V x 3, m): max over mesh edges of
/// max(l_to / l_rest - 1, 0) - max(l_from / l_rest - 1, 0), 0 when no edge stretches more; an
/// edge unfolding from compression to its rest length does not count. What SubstepConfig bounds.
double max_stretch_growth(const ClothModel& cloth, const Points& from, const Points& to);
/// Sum over the cloth's free (unpinned) vertices of |a_v - b_v|^2 (m^2; a, b: V x 3), and how
/// many vertices that is: the parts of an RMS distance that can be pooled over frames.
std::pair<double, int> free_squared_distance(const ClothModel& cloth, const Points& a,
                                             const Points& b);
/// Deepest penetration (m, >= 0) of garment vertices into the body, via nearest face normals.
double max_penetration(const Points& x, const TriangleBVH& body_bvh, double search_radius);
/// The deepest vertex of x inside the body (as max_penetration()): depth (m, >= 0) and vertex
/// (-1 when none is inside), and how many vertices are inside (as count_inside()).
struct Penetration {
  double depth = 0;
  int vertex = -1;
  int inside = 0;
};
/// With `cloth` and `deepest_free` given, *deepest_free gets the same over the cloth's free
/// vertices only (a pinned vertex follows its frame, and no solver can move it out of the body);
/// its `inside` is not counted (0).
Penetration deepest_penetration(const Points& x, const TriangleBVH& body_bvh, double search_radius,
                                const ClothModel* cloth = nullptr,
                                Penetration* deepest_free = nullptr);
/// The body surface nearest to a point, for reports: the nearest body face within
/// `search_radius` (m; -1 when none is that near), the signed distance (m) to it along its
/// normal (negative inside; 0 when none), and its link, an index into body->link_names() (a face
/// belongs to its first vertex's link in `vertex_link`, BodyModel::vertex_link() for the
/// vertices of body_bvh; -1 when `vertex_link` does not cover it: a body given as meshes has
/// no links).
struct NearestLink {
  int face = -1;
  int link = -1;
  double distance = 0;
};
NearestLink nearest_body_link(const Vec3& point, const TriangleBVH& body_bvh,
                              const std::vector<int>& vertex_link, double search_radius);
/// Garment vertices inside the body: negative signed distance to the nearest body face within
/// `search_radius` (m), by that face's normal (as max_penetration()).
int count_inside(const Points& x, const TriangleBVH& body_bvh, double search_radius);
/// Moves a point (world, m) that is inside the body (negative signed distance to the nearest
/// body face within `search_radius`, as max_penetration()) onto that face's plane, `clearance`
/// (m, >= 0) out along its normal; repeated (up to 4 times) where the point lands inside another
/// face, as in a crease between two links. Returns how far it moved (m; 0: it was outside).
double lift_out_of_body(Vec3& point, const TriangleBVH& body_bvh, double search_radius,
                        double clearance);
/// The corrections of a network step `x` (N x 3, world, m) of garment `cloth` that `config`
/// turns on, as Simulator::step applies them after the line search: the strain limit
/// (config.strain_limit, limit_edge_stretch()), then the lift of the free vertices inside the
/// body at t+1 (config.lift_out_of_body, against `body_next`; none when it is null), and while
/// the lift moves vertices and the limit is on, both again, four rounds at most (the last word
/// is the lift's: no free vertex is left inside, some edges can be over the bound). The first
/// round's counts go into
/// *report's free_lifted, max_free_lift, strain_limited_edges and stretch_before_limit when given
/// (the caller zeroes them). No allocation. Throws Error from limit_edge_stretch() on a wrong
/// size of `x`.
void correct_network_step(const ClothModel& cloth, const NetworkSolverConfig& config,
                          const PhysicsParams& physics, const TriangleBVH* body_next, Points& x,
                          GarmentStepReport* report = nullptr);
/// lift_out_of_body() for every free vertex of `x` (one not pinned in `cloth`; x has its
/// vertex count): returns how many were inside and moved, and the longest move (m) in
/// *max_lift when given. No allocation.
int lift_free_vertices_out_of_body(Points& x, const ClothModel& cloth, const TriangleBVH& body_bvh,
                                   double search_radius, double clearance,
                                   double* max_lift = nullptr);

}  // namespace hood_cloth
