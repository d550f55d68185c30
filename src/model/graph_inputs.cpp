#include "hood_cloth/model/graph_inputs.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/physics/jacobi_step.h"

namespace hood_cloth {
namespace {

void check_rows(const Points* p, Eigen::Index rows, const char* what, const std::string& name) {
  if (p == nullptr) throw ModelError(fmt::format("GraphBuilder({}): {} is null", name, what));
  if (p->rows() != rows) {
    throw ModelError(
        fmt::format("GraphBuilder({}): {} has {} rows, expected {}", name, what, p->rows(), rows));
  }
}

void push3(std::vector<float>& out, const Vec3& v) {
  out.push_back(static_cast<float>(v.x()));
  out.push_back(static_cast<float>(v.y()));
  out.push_back(static_cast<float>(v.z()));
}

}  // namespace

GarmentGraph GarmentGraph::build(const TriMesh& rest, std::vector<int> pinned,
                                 int num_coarse_levels, const std::string& name) {
  GarmentGraph g;
  g.name = name;
  g.faces = rest.faces;
  g.rest = rest.vertices;
  const int n = rest.num_vertices();
  std::sort(pinned.begin(), pinned.end());
  pinned.erase(std::unique(pinned.begin(), pinned.end()), pinned.end());
  if (!pinned.empty() && (pinned.front() < 0 || pinned.back() >= n)) {
    throw ModelError(fmt::format("GarmentGraph::build({}): pinned vertex {} out of range [0, {})",
                                 name, pinned.front() < 0 ? pinned.front() : pinned.back(), n));
  }
  g.pinned = std::move(pinned);
  g.node_type.assign(n, kNodeNormal);
  for (int v : g.pinned) g.node_type[v] = kNodePinned;

  // The energies' view of the rest shape; its topology is the hierarchy's too.
  auto geometry = std::make_shared<ClothModel>(ClothModel::build(rest, Material{}, g.pinned, name));
  g.jacobi_coefficients = jacobi_stiffness_coefficients(*geometry);
  HierarchyOptions options;
  options.num_coarse_levels = num_coarse_levels;
  g.hierarchy = build_hierarchy(geometry->topology, options);
  g.geometry = std::move(geometry);

  const int levels = g.hierarchy.num_levels();
  g.on_level.assign(levels, std::vector<std::uint8_t>(n, 0));
  g.rest_edge.resize(levels);
  for (int l = 0; l < levels; ++l) {
    const EdgeSet& e = g.hierarchy.levels[l];
    std::vector<float>& re = g.rest_edge[l];
    re.reserve(4 * static_cast<size_t>(e.size()));
    for (int k = 0; k < e.size(); ++k) {
      const int s = e.senders[k], r = e.receivers[k];
      g.on_level[l][s] = 1;
      g.on_level[l][r] = 1;
      const Vec3 d = (g.rest.row(s) - g.rest.row(r)).transpose();
      push3(re, d);
      re.push_back(static_cast<float>(d.norm()));
    }
  }
  return g;
}

GraphBuilder::GraphBuilder(const NetworkConfig& config) : config_(config) {
  config_.validate("GraphBuilder");
  used_levels_ = schedule_levels(config_.steps());
}

void GraphBuilder::clear_batch_scratch() {
  body_features_.clear();
  body_vertex_.clear();
  body_count_.clear();
  pair_cloth_.clear();
  pair_body_.clear();
  pair_features_.clear();
}

void GraphBuilder::begin(GraphBatch* batch) {
  clear_batch_scratch();
  GraphBatch& b = *batch;
  b.num_cloth = b.num_nodes = 0;
  b.node_width = config_.node_continuous_features();
  b.cloth_offset.assign(1, 0);
  b.body_offset.clear();
  b.node_features.clear();
  b.node_type.clear();
  b.node_level.clear();
  b.levels.resize(config_.num_levels());
  for (EdgeArrays& e : b.levels) {
    e.senders.clear();
    e.receivers.clear();
    e.features.clear();
  }
  b.body.senders.clear();
  b.body.receivers.clear();
  b.body.features.clear();
  b.on_level.resize(config_.num_levels());
  for (auto& m : b.on_level) m.clear();
  b.x_curr.clear();
  b.x_prev.clear();
  b.pin_target.clear();
  b.pinned.clear();
  b.body_vertex.clear();
}

void GraphBuilder::add(const GarmentStepInput& in, GraphBatch* batch) {
  if (in.graph == nullptr) throw ModelError("GraphBuilder::add: graph is null");
  const GarmentGraph& g = *in.graph;
  const std::string& name = g.name;
  const int n = g.num_vertices();
  check_rows(in.x_prev, n, "x_prev", name);
  check_rows(in.x_curr, n, "x_curr", name);
  if (in.pin_targets != nullptr) check_rows(in.pin_targets, n, "pin_targets", name);
  if (in.mass == nullptr || in.mass->size() != n || !(in.mass->minCoeff() > 0.0)) {
    throw ModelError(fmt::format("GraphBuilder({}): mass must hold {} positive values", name, n));
  }
  if (!(in.dt > 0.0) || !std::isfinite(in.dt)) {
    throw ModelError(
        fmt::format("GraphBuilder({}): dt must be finite and > 0 s, got {}", name, in.dt));
  }
  if (g.hierarchy.num_levels() < config_.num_levels()) {
    throw ModelError(fmt::format(
        "GraphBuilder({}): the garment graph has {} hierarchy levels, the network needs {}", name,
        g.hierarchy.num_levels(), config_.num_levels()));
  }
  const bool has_body = in.body_curr != nullptr;
  if (has_body) {
    const Eigen::Index nb = in.body_curr->rows();
    check_rows(in.body_next, nb, "body_next", name);
    check_rows(in.body_normals, nb, "body_normals", name);
    if (in.body_prev != nullptr) check_rows(in.body_prev, nb, "body_prev", name);
    if (in.body_grid == nullptr || in.body_grid->num_points() != nb) {
      throw ModelError(fmt::format(
          "GraphBuilder({}): body_grid must be built on the {} body vertices at t", name, nb));
    }
  }
  GraphBatch& b = *batch;
  const int offset = b.num_cloth;
  const float dt = static_cast<float>(in.dt);
  const std::array<float, 3> mat = material_features(in.material, config_.material_range);

  // Positions the features see: pinned vertices at their target, with velocity target - x_t.
  x_feat_ = *in.x_curr;
  const Points& targets = in.pin_targets != nullptr ? *in.pin_targets : *in.x_curr;
  for (int v : g.pinned) x_feat_.row(v) = targets.row(v);
  vertex_normals(x_feat_, g.faces, normals_);
  const bool jacobi = config_.jacobi_step_feature;
  if (jacobi) {
    x_inertial_ = 2.0 * *in.x_curr - *in.x_prev;
    for (int v : g.pinned) x_inertial_.row(v) = targets.row(v);
    jacobi_step(*g.geometry, g.jacobi_coefficients, in.material, *in.mass,
                config_.feature_thickness, config_.feature_gravity, in.dt, x_inertial_,
                &jacobi_step_);
  }

  for (int v = 0; v < n; ++v) {
    const bool pin = g.node_type[v] == kNodePinned;
    const Vec3 vel = pin ? Vec3((targets.row(v) - in.x_curr->row(v)).transpose())
                         : Vec3((in.x_curr->row(v) - in.x_prev->row(v)).transpose());
    push3(b.node_features, vel);
    push3(b.node_features, normals_.row(v).transpose());
    b.node_features.push_back(dt);
    b.node_features.push_back(static_cast<float>(std::log((*in.mass)[v])));
    if (jacobi) push3(b.node_features, pin ? Vec3::Zero() : Vec3(jacobi_step_.row(v).transpose()));
    b.node_features.insert(b.node_features.end(), mat.begin(), mat.end());
    b.node_type.push_back(g.node_type[v]);
    b.node_level.push_back(g.hierarchy.vertex_level[v]);
    push3(b.x_curr, in.x_curr->row(v).transpose());
    push3(b.x_prev, in.x_prev->row(v).transpose());
    push3(b.pin_target, targets.row(v).transpose());
    b.pinned.push_back(pin ? 1 : 0);
  }
  for (int l = 0; l < config_.num_levels(); ++l) {
    b.on_level[l].insert(b.on_level[l].end(), g.on_level[l].begin(), g.on_level[l].end());
  }
  for (int l : used_levels_) {
    const EdgeSet& es = g.hierarchy.levels[l];
    EdgeArrays& out = b.levels[l];
    const float* rest = g.rest_edge[l].data();
    for (int k = 0; k < es.size(); ++k) {
      const int s = es.senders[k], r = es.receivers[k];
      out.senders.push_back(offset + s);
      out.receivers.push_back(offset + r);
      const Vec3 d = (x_feat_.row(s) - x_feat_.row(r)).transpose();
      push3(out.features, d);
      out.features.push_back(static_cast<float>(d.norm()));
      out.features.insert(out.features.end(), rest + 4 * k, rest + 4 * k + 4);
      out.features.push_back(dt);
      out.features.insert(out.features.end(), mat.begin(), mat.end());
    }
  }

  int body_nodes = 0;
  if (has_body) {
    find_body_edges(x_feat_, *in.body_grid, config_.body_edge_radius, &body_edges_);
    const Eigen::Index nb = in.body_curr->rows();
    if (static_cast<Eigen::Index>(body_node_.size()) < nb) body_node_.resize(nb, -1);
    const int base = static_cast<int>(body_vertex_.size());
    for (int p = 0; p < body_edges_.size(); ++p) {
      const int v = body_edges_.garment[p], bv = body_edges_.body[p];
      if (body_node_[bv] < 0) {
        body_node_[bv] = base + body_nodes++;
        body_vertex_.push_back(bv);
        const Vec3 vel = in.body_prev != nullptr
                             ? Vec3((in.body_curr->row(bv) - in.body_prev->row(bv)).transpose())
                             : Vec3::Zero();
        push3(body_features_, vel);
        push3(body_features_, in.body_normals->row(bv).transpose());
        body_features_.push_back(dt);
        // HOOD gives body nodes -1 for log(mass) and the material values.
        body_features_.push_back(-1.f);
        if (config_.jacobi_step_feature) body_features_.insert(body_features_.end(), 3, 0.f);
        body_features_.insert(body_features_.end(), {-1.f, -1.f, -1.f});
      }
      pair_cloth_.push_back(offset + v);
      pair_body_.push_back(body_node_[bv]);
      const Vec3 d = (x_feat_.row(v) - in.body_curr->row(bv)).transpose();
      const Vec3 dn = (x_feat_.row(v) - in.body_next->row(bv)).transpose();
      push3(pair_features_, d);
      pair_features_.push_back(static_cast<float>(d.norm()));
      push3(pair_features_, dn);
      pair_features_.push_back(static_cast<float>(dn.norm()));
      pair_features_.push_back(dt);
    }
    for (int j = base; j < base + body_nodes; ++j) body_node_[body_vertex_[j]] = -1;
  }
  body_count_.push_back(body_nodes);
  b.num_cloth += n;
  b.cloth_offset.push_back(b.num_cloth);
}

void GraphBuilder::finish(GraphBatch* batch) {
  GraphBatch& b = *batch;
  const int nbody = static_cast<int>(body_vertex_.size());
  b.num_nodes = b.num_cloth + nbody;
  b.node_features.insert(b.node_features.end(), body_features_.begin(), body_features_.end());
  b.node_type.insert(b.node_type.end(), nbody, kNodeBody);
  b.node_level.insert(b.node_level.end(), nbody, 0);
  b.body_vertex = body_vertex_;
  b.body_offset.assign(1, b.num_cloth);
  for (int c : body_count_) b.body_offset.push_back(b.body_offset.back() + c);

  const size_t pairs = pair_cloth_.size();
  EdgeArrays& e = b.body;
  e.senders.resize(2 * pairs);
  e.receivers.resize(2 * pairs);
  e.features.resize(2 * pairs * kBodyEdgeFeatures);
  for (size_t p = 0; p < pairs; ++p) {
    const std::int64_t c = pair_cloth_[p], bn = b.num_cloth + pair_body_[p];
    e.senders[p] = c;
    e.receivers[p] = bn;
    e.senders[pairs + p] = bn;
    e.receivers[pairs + p] = c;
    const float* f = &pair_features_[p * kBodyEdgeFeatures];
    float* fwd = &e.features[p * kBodyEdgeFeatures];
    float* rev = &e.features[(pairs + p) * kBodyEdgeFeatures];
    for (int k = 0; k < kBodyEdgeFeatures; ++k) {
      fwd[k] = f[k];
      // Vectors (columns 0-2 and 4-6) flip with the direction; norms and dt do not.
      const bool vector = k < 3 || (k >= 4 && k < 7);
      rev[k] = vector ? -f[k] : f[k];
    }
  }
  clear_batch_scratch();
}

void body_pairs_on_levels(const GraphBatch& batch, const std::vector<int>& levels,
                          std::vector<std::int64_t>* out) {
  out->clear();
  const int pairs = batch.num_body_pairs();
  for (int p = 0; p < pairs; ++p) {
    const std::int64_t c = batch.body.senders[p];
    bool keep = levels.empty();
    for (int l : levels) keep = keep || batch.on_level[l][c] != 0;
    if (keep) out->push_back(p);
  }
}

namespace {

// The node normaliser covers every continuous column but the material values.
void check_node_width(const GraphBatch& batch, const FeatureNormalizer& node, const char* where) {
  constexpr int kMaterialColumns = kNodeContinuousFeatures - kNodeNormalizedFeatures;
  if (batch.node_width != node.size() + kMaterialColumns) {
    throw ModelError(fmt::format(
        "{}: the batch has {} node features, the node normaliser fits {} (+3 material values)",
        where, batch.node_width, node.size()));
  }
}

}  // namespace

void accumulate_batch(const GraphBatch& batch, Normalizers* normalizers) {
  check_node_width(batch, normalizers->node, "accumulate_batch");
  normalizers->node.accumulate(batch.node_features.data(), batch.num_nodes, batch.node_width);
  for (size_t l = 0; l < batch.levels.size() && l < normalizers->edge.size(); ++l) {
    const EdgeArrays& e = batch.levels[l];
    if (e.size() > 0) normalizers->edge[l].accumulate(e.features.data(), e.size(), kEdgeFeatures);
  }
  if (batch.body.size() > 0) {
    normalizers->body_edge.accumulate(batch.body.features.data(), batch.body.size(),
                                      kBodyEdgeFeatures);
  }
}

void normalize_batch(const Normalizers& normalizers, GraphBatch* batch) {
  check_node_width(*batch, normalizers.node, "normalize_batch");
  normalizers.node.normalize(batch->node_features.data(), batch->num_nodes, batch->node_width);
  for (size_t l = 0; l < batch->levels.size() && l < normalizers.edge.size(); ++l) {
    EdgeArrays& e = batch->levels[l];
    if (e.size() > 0) normalizers.edge[l].normalize(e.features.data(), e.size(), kEdgeFeatures);
  }
  normalizers.body_edge.normalize(batch->body.features.data(), batch->body.size(),
                                  kBodyEdgeFeatures);
}

}  // namespace hood_cloth
