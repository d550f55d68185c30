// The network's input graph for one step, as plain arrays: garment graphs (static, built once per
// garment) and the per-step batch of node and edge features of several garments concatenated
// (indices offset per garment). Shared by the libtorch trainer and the inference engine.
// Method doc section 1 (features) and 2 (hierarchy).
//
// Node layout of a batch: the cloth nodes of garment 0, garment 1, ... (num_cloth in all), then
// the body nodes of garment 0, garment 1, ... Body nodes are the body vertices that a body edge
// touches, one node per (garment, body vertex).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/graph/body_edges.h"
#include "hood_cloth/graph/hierarchy.h"
#include "hood_cloth/model/network_config.h"
#include "hood_cloth/model/normalizer.h"
#include "hood_cloth/physics/cloth.h"

namespace hood_cloth {

/// What never changes about one garment's graph.
struct GarmentGraph {
  std::string name;
  Triangles faces;             ///< F x 3
  Points rest;                 ///< N x 3 rest positions (m)
  std::vector<int> pinned;     ///< sorted pinned vertex indices
  std::vector<int> node_type;  ///< N: kNodeNormal or kNodePinned
  GraphHierarchy hierarchy;    ///< levels: fine mesh edges first
  /// on_level[l][v] != 0 when vertex v lies on an edge of level l (the nodes of that level).
  std::vector<std::vector<std::uint8_t>> on_level;
  /// Per level, the rest-shape part of every directed edge's features: X_src - X_dst (3) and its
  /// norm, 4 floats per edge.
  std::vector<std::vector<float>> rest_edge;
  /// The rest shape as the energies see it (its material is a placeholder) and the per-vertex
  /// stiffness coefficients of the Jacobi-step feature (physics/jacobi_step.h).
  std::shared_ptr<const ClothModel> geometry;
  Eigen::VectorXd jacobi_coefficients;

  /// Number of garment vertices (N).
  int num_vertices() const { return static_cast<int>(rest.rows()); }
  /// Builds the graph of a rest mesh (manifold, consistently oriented) with `num_coarse_levels`
  /// coarse levels. Throws ModelError naming `name` on pinned indices out of range; MeshError /
  /// GraphError from the topology and hierarchy builders; PhysicsError from ClothModel::build
  /// (degenerate or inconsistently oriented rest triangles).
  static GarmentGraph build(const TriMesh& rest, std::vector<int> pinned, int num_coarse_levels,
                            const std::string& name);
};

/// Directed edges of one edge set with their features (row-major, `width` floats per edge).
struct EdgeArrays {
  std::vector<std::int64_t> senders, receivers;
  std::vector<float> features;
  /// Number of directed edges.
  int size() const { return static_cast<int>(senders.size()); }
};

/// One step's input graph for a batch of garments (layout: see the top of this file).
struct GraphBatch {
  int num_cloth = 0;  ///< cloth nodes, rows [0, num_cloth)
  int num_nodes = 0;  ///< all nodes, body nodes in [num_cloth, num_nodes)
  /// Cloth nodes of garment g: [cloth_offset[g], cloth_offset[g + 1]); size garments + 1.
  std::vector<int> cloth_offset{0};
  /// Body nodes of garment g: [body_offset[g], body_offset[g + 1]) (global node indices).
  std::vector<int> body_offset;
  /// Continuous features per node: NetworkConfig::node_continuous_features().
  int node_width = kNodeContinuousFeatures;
  /// num_nodes x node_width (see network_config.h), raw until normalize_batch().
  std::vector<float> node_features;
  std::vector<std::int64_t> node_type;   ///< num_nodes, NodeType
  std::vector<std::int64_t> node_level;  ///< num_nodes, deepest hierarchy level (body: 0)
  /// Garment edges per hierarchy level (kEdgeFeatures wide); empty for levels the schedule
  /// does not use.
  std::vector<EdgeArrays> levels;
  /// Body edges (kBodyEdgeFeatures wide), 2P entries: [0, P) cloth -> body, [P, 2P) the same
  /// pairs body -> cloth (vectors negated).
  EdgeArrays body;
  /// on_level[l][c] != 0 when cloth node c lies on an edge of level l.
  std::vector<std::vector<std::uint8_t>> on_level;
  /// Per cloth node (num_cloth x 3, m): positions at t and t-1 (unmodified by pins), the pin
  /// target at t+1 (pinned rows only; others copy x_t), and whether the node is pinned.
  std::vector<float> x_curr, x_prev, pin_target;
  std::vector<std::uint8_t> pinned;
  /// Body-vertex index of every body node (num_nodes - num_cloth).
  std::vector<int> body_vertex;

  /// Garments in the batch.
  int num_garments() const { return static_cast<int>(cloth_offset.size()) - 1; }
  /// Garment-body vertex pairs (P; body holds 2P directed edges).
  int num_body_pairs() const { return body.size() / 2; }
};

/// One garment's state at a step, the input of GraphBuilder::add().
struct GarmentStepInput {
  const GarmentGraph* graph = nullptr;
  const Points* x_prev = nullptr;         ///< N x 3, m, at t-1
  const Points* x_curr = nullptr;         ///< N x 3, m, at t
  const Points* pin_targets = nullptr;    ///< N x 3 (pinned rows read), m, at t+1; null: x_t
  const Eigen::VectorXd* mass = nullptr;  ///< N, kg
  Material material;
  double dt = 1.0 / 30.0;  ///< s
  /// The body (may all be null: no body). Positions at t-1, t, t+1 (nb x 3, m), its area-weighted
  /// unit vertex normals at t, and a PointGrid built on *body_curr.
  const Points* body_prev = nullptr;
  const Points* body_curr = nullptr;
  const Points* body_next = nullptr;
  const Points* body_normals = nullptr;
  const PointGrid* body_grid = nullptr;
};

/// Builds GraphBatch arrays from garment states; keeps its scratch buffers between calls, so a
/// step allocates nothing once the buffers have grown.
class GraphBuilder {
 public:
  /// Throws ModelError when `config` is invalid.
  explicit GraphBuilder(const NetworkConfig& config);
  /// Starts a new batch in `batch` (cleared, capacity kept); drops an unfinished one.
  void begin(GraphBatch* batch);
  /// Appends one garment (features raw). Body edges: each garment vertex to its nearest body
  /// vertex within config.body_edge_radius (graph/body_edges.h). Pinned vertices enter the
  /// features at their pin target with velocity target - x_t, as HOOD's replace_pinned_verts
  /// does, so the network sees where the pins go. With config.jacobi_step_feature, the cloth
  /// nodes get the Jacobi step at the inertial guess (pinned ones at their targets; pinned and
  /// body nodes get 0). Throws ModelError on null or mismatched
  /// inputs, a graph built with fewer levels than the config needs, or non-positive masses.
  void add(const GarmentStepInput& input, GraphBatch* batch);
  /// Finishes the batch: appends the body nodes after the cloth nodes and offsets their indices.
  void finish(GraphBatch* batch);
  /// The network configuration the features are built for.
  const NetworkConfig& config() const { return config_; }
  /// Hierarchy levels whose edges the schedule uses.
  const std::vector<int>& used_levels() const { return used_levels_; }

 private:
  NetworkConfig config_;
  std::vector<int> used_levels_;
  BodyEdges body_edges_;
  Points normals_, x_feat_, x_inertial_, jacobi_step_;
  std::vector<int> body_node_;  // body vertex -> local body node index (-1 none), per garment
  // Body nodes of the batch in progress, appended by finish().
  std::vector<float> body_features_;
  std::vector<int> body_vertex_;
  std::vector<int> body_count_;  // per garment
  // Body pairs of the batch in progress: cloth node, local body node, cloth -> body features.
  std::vector<std::int64_t> pair_cloth_, pair_body_;
  std::vector<float> pair_features_;

  // Empties the batch in progress (keeps the capacity: no allocation in steady state).
  void clear_batch_scratch();
};

/// Indices p in [0, P) of the body pairs whose cloth node lies on an edge of any of `levels`
/// (empty `levels`: every pair), into `out` (cleared). The body-edge restriction of a schedule
/// step (ScheduleStep::body_levels).
void body_pairs_on_levels(const GraphBatch& batch, const std::vector<int>& levels,
                          std::vector<std::int64_t>* out);

/// Adds the batch's features to the normalisers' statistics (all nodes, every used level's
/// edges, body edges in both directions). Throws ModelError when a normaliser is frozen.
void accumulate_batch(const GraphBatch& batch, Normalizers* normalizers);
/// Standardises the batch's features in place (material columns untouched).
void normalize_batch(const Normalizers& normalizers, GraphBatch* batch);

}  // namespace hood_cloth
