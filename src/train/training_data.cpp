#include "hood_cloth/train/training_data.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

#include "hood_cloth/mesh/topology.h"

namespace hood_cloth {
namespace {

// Inverse-square distance weights, softened at this distance (m) so a vertex on top of a body
// vertex does not take all its weight from it.
constexpr double kSkinSoftening = 0.01;

}  // namespace

SkinningOptions skinning_options(const TrainConfig& config) {
  SkinningOptions s;
  s.neighbors = config.skinning_neighbors;
  s.smoothing_iterations = config.skinning_smoothing;
  return s;
}

PosableBody::PosableBody(const assets::Mannequin& mannequin) {
  const std::vector<TriMesh> meshes = assets::mannequin_link_meshes(mannequin);
  int nv = 0, nf = 0;
  for (const TriMesh& m : meshes) {
    nv += m.num_vertices();
    nf += m.num_faces();
  }
  local_.resize(nv, 3);
  faces_.resize(nf, 3);
  vertex_link_.reserve(nv);
  int v0 = 0, f0 = 0;
  for (size_t l = 0; l < meshes.size(); ++l) {
    const TriMesh& m = meshes[l];
    local_.middleRows(v0, m.num_vertices()) = m.vertices;
    faces_.middleRows(f0, m.num_faces()) = m.faces.array() + v0;
    vertex_link_.insert(vertex_link_.end(), m.num_vertices(), static_cast<int>(l));
    v0 += m.num_vertices();
    f0 += m.num_faces();
  }
}

void PosableBody::pose(const std::vector<Isometry>& link_poses, Points* out) const {
  if (out->rows() != local_.rows()) out->resize(local_.rows(), 3);
  for (Eigen::Index v = 0; v < local_.rows(); ++v) {
    out->row(v) = (link_poses[vertex_link_[v]] * Vec3(local_.row(v).transpose())).transpose();
  }
}

TrainingData::TrainingData(const std::vector<std::string>& garment_names,
                           const NetworkConfig& network, const SkinningOptions& skinning,
                           std::vector<JointMotion> motions)
    : body_edge_radius_(network.body_edge_radius),
      mannequin_(assets::make_mannequin()),
      body_(mannequin_),
      motions_(motions.empty() ? assets::make_default_motions() : std::move(motions)),
      external_(assets::make_gripper_motion()) {
  for (const JointMotion& m : motions_) {
    if (m.num_frames() == 0)
      throw TrainError(fmt::format("TrainingData: motion '{}' is empty", m.name));
    for (const Eigen::VectorXd& q : m.positions) {
      if (q.size() != static_cast<Eigen::Index>(mannequin_.joints.size())) {
        throw TrainError(fmt::format(
            "TrainingData: motion '{}' has {} joint values per frame, the mannequin {} joints",
            m.name, q.size(), mannequin_.joints.size()));
      }
    }
  }
  const Eigen::VectorXd q0 =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(mannequin_.joints.size()));
  rest_frames_ = mannequin_.link_poses(q0, mannequin_.rest_root);
  for (const auto& link : mannequin_.links) frame_names_.push_back(link.name);
  const auto gripper_rest = assets::gripper_rest_poses();
  for (const std::string& name : external_.frame_names) {
    frame_names_.push_back(name);
    const auto it = std::find_if(gripper_rest.begin(), gripper_rest.end(),
                                 [&](const auto& p) { return p.first == name; });
    if (it == gripper_rest.end()) {
      throw TrainError(fmt::format("TrainingData: external frame '{}' has no rest pose", name));
    }
    rest_frames_.push_back(it->second);
  }
  for (const Isometry& t : rest_frames_) rest_inverse_.push_back(t.inverse());
  const int num_links = static_cast<int>(mannequin_.links.size());

  Points body_rest;
  body_.pose(std::vector<Isometry>(rest_frames_.begin(), rest_frames_.begin() + num_links),
             &body_rest);

  std::vector<assets::GarmentAsset> assets_list = assets::make_default_garments();
  for (const std::string& name : garment_names) {
    if (std::none_of(assets_list.begin(), assets_list.end(),
                     [&](const auto& a) { return a.name == name; })) {
      std::vector<std::string> known;
      for (const auto& a : assets_list) known.push_back(a.name);
      throw TrainError(fmt::format("TrainingData: unknown garment '{}' (default garments: {})",
                                   name, fmt::join(known, ", ")));
    }
  }
  if (skinning.neighbors < 1 || skinning.smoothing_iterations < 0 || skinning.max_frames < 1) {
    throw TrainError(
        fmt::format("TrainingData: invalid skinning options (neighbors {}, smoothing "
                    "{}, max_frames {})",
                    skinning.neighbors, skinning.smoothing_iterations, skinning.max_frames));
  }
  const int k = skinning.neighbors;
  for (const std::string& wanted : garment_names) {
    const assets::GarmentAsset& a = *std::find_if(assets_list.begin(), assets_list.end(),
                                                  [&](const auto& g) { return g.name == wanted; });
    TrainingGarment g;
    g.name = a.name;
    g.rest = a.rest;
    g.material = a.material;
    std::vector<std::pair<int, int>> pins;  // vertex, frame
    for (const auto& set : a.pins) {
      const auto it = std::find(frame_names_.begin(), frame_names_.end(), set.frame);
      if (it == frame_names_.end()) {
        throw TrainError(
            fmt::format("TrainingData: garment '{}' pin set '{}' follows unknown "
                        "frame '{}'",
                        a.name, set.name, set.frame));
      }
      const int f = static_cast<int>(it - frame_names_.begin());
      for (int v : set.vertices) pins.emplace_back(v, f);
      g.external_frames = g.external_frames || f >= num_links;
    }
    std::sort(pins.begin(), pins.end());
    pins.erase(std::unique(pins.begin(), pins.end(),
                           [](const auto& x, const auto& y) { return x.first == y.first; }),
               pins.end());
    g.pin_local.resize(static_cast<Eigen::Index>(pins.size()), 3);
    for (size_t i = 0; i < pins.size(); ++i) {
      g.pinned.push_back(pins[i].first);
      g.pin_frame.push_back(pins[i].second);
      g.pin_local.row(static_cast<Eigen::Index>(i)) =
          (rest_inverse_[pins[i].second] * Vec3(a.rest.vertices.row(pins[i].first).transpose()))
              .transpose();
    }

    // Skinning: each vertex's `neighbors` nearest candidates among body vertices (their link)
    // and pinned vertices (their frame) vote with inverse-square distance weights; the weights
    // are then averaged over mesh neighbours (pinned vertices fixed to their own frame) and the
    // strongest max_frames kept.
    const int n = a.rest.num_vertices();
    const int nf = static_cast<int>(frame_names_.size());
    Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, nf);
    const Eigen::Index nb = body_rest.rows();
    for (int v = 0; v < n; ++v) {
      const Vec3 x = a.rest.vertices.row(v).transpose();
      std::priority_queue<std::pair<double, int>> best;  // (d^2, frame), largest on top
      const auto offer = [&](double d2, int frame) {
        if (static_cast<int>(best.size()) < k) {
          best.emplace(d2, frame);
        } else if (d2 < best.top().first) {
          best.pop();
          best.emplace(d2, frame);
        }
      };
      for (Eigen::Index b = 0; b < nb; ++b) {
        offer((body_rest.row(b).transpose() - x).squaredNorm(), body_.vertex_link()[b]);
      }
      for (size_t i = 0; i < pins.size(); ++i) {
        offer((a.rest.vertices.row(pins[i].first).transpose() - x).squaredNorm(), pins[i].second);
      }
      for (; !best.empty(); best.pop()) {
        w(v, best.top().second) += 1.0 / (best.top().first + kSkinSoftening * kSkinSoftening);
      }
      w.row(v) /= w.row(v).sum();
    }
    const MeshTopology topology = build_topology(a.rest);
    Eigen::MatrixXd next = w;
    for (int it = 0; it < skinning.smoothing_iterations; ++it) {
      for (int v = 0; v < n; ++v) {
        const int begin = topology.adjacency_offsets[v], end = topology.adjacency_offsets[v + 1];
        next.row(v) = w.row(v);
        for (int j = begin; j < end; ++j) next.row(v) += w.row(topology.adjacency[j]);
        next.row(v) /= static_cast<double>(1 + end - begin);
      }
      for (size_t i = 0; i < pins.size(); ++i) {
        next.row(pins[i].first).setZero();
        next(pins[i].first, pins[i].second) = 1.0;
      }
      w.swap(next);
    }
    const int kept = std::min(skinning.max_frames, nf);
    g.skin_k = kept;
    g.skin_frame.assign(static_cast<size_t>(n) * kept, 0);
    g.skin_weight.assign(static_cast<size_t>(n) * kept, 0.0);
    std::vector<int> order(nf);
    for (int v = 0; v < n; ++v) {
      std::iota(order.begin(), order.end(), 0);
      std::partial_sort(order.begin(), order.begin() + kept, order.end(),
                        [&](int x, int y) { return w(v, x) > w(v, y); });
      double total = 0;
      for (int i = 0; i < kept; ++i) total += w(v, order[i]);
      for (int i = 0; i < kept; ++i) {
        g.skin_frame[static_cast<size_t>(v) * kept + i] = order[i];
        g.skin_weight[static_cast<size_t>(v) * kept + i] = w(v, order[i]) / total;
      }
    }
    g.graph = GarmentGraph::build(g.rest, g.pinned, network.num_coarse_levels, g.name);
    garments_.push_back(std::move(g));
  }
}

std::vector<int> TrainingData::motion_indices(bool held_out) const {
  std::vector<int> out;
  for (size_t m = 0; m < motions_.size(); ++m) {
    if (motions_[m].held_out == held_out) out.push_back(static_cast<int>(m));
  }
  return out;
}

int TrainingData::sequence_length(const TrainingGarment& garment, int motion) const {
  return garment.external_frames ? external_.num_frames() : motions_.at(motion).num_frames();
}

void TrainingData::frame_poses(int motion, int k, std::vector<Isometry>* out) const {
  const JointMotion& m = motions_.at(motion);
  const int i = std::clamp(k, 0, m.num_frames() - 1);
  mannequin_.link_poses(m.positions[i], m.root_poses[i]).swap(*out);
  const int e = std::clamp(k, 0, external_.num_frames() - 1);
  for (size_t f = 0; f < external_.frame_names.size(); ++f) out->push_back(external_.poses[f][e]);
}

void TrainingData::pose_body(const std::vector<Isometry>& frames, Points* out) const {
  body_.pose(frames, out);
}

void TrainingData::skin(const TrainingGarment& g, const std::vector<Isometry>& frames,
                        Points* out) const {
  const int n = g.rest.num_vertices();
  if (out->rows() != n) out->resize(n, 3);
  std::vector<Eigen::Matrix<double, 3, 4>> blend(frames.size());
  for (size_t f = 0; f < frames.size(); ++f)
    blend[f] = (frames[f] * rest_inverse_[f]).matrix().topRows<3>();
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector4d x(g.rest.vertices(v, 0), g.rest.vertices(v, 1), g.rest.vertices(v, 2),
                            1.0);
    Vec3 y = Vec3::Zero();
    for (int i = 0; i < g.skin_k; ++i) {
      const size_t j = static_cast<size_t>(v) * g.skin_k + i;
      if (g.skin_weight[j] > 0.0) y += g.skin_weight[j] * (blend[g.skin_frame[j]] * x);
    }
    out->row(v) = y.transpose();
  }
  pin_targets(g, frames, out);
}

void TrainingData::pin_targets(const TrainingGarment& g, const std::vector<Isometry>& frames,
                               Points* out) const {
  if (out->rows() != g.rest.num_vertices()) *out = g.rest.vertices;
  for (size_t i = 0; i < g.pinned.size(); ++i) {
    out->row(g.pinned[i]) =
        (frames[g.pin_frame[i]] * Vec3(g.pin_local.row(static_cast<Eigen::Index>(i)).transpose()))
            .transpose();
  }
}

Material sample_material(const MaterialRange& r, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::log(lo) + u(rng) * (std::log(hi) - std::log(lo)));
  };
  Material m;
  m.area_density = r.area_density_min + u(rng) * (r.area_density_max - r.area_density_min);
  m.mu = log_uniform(r.mu_min, r.mu_max);
  m.lambda = r.lambda_min + u(rng) * (r.lambda_max - r.lambda_min);
  m.bending = log_uniform(r.bending_min, r.bending_max);
  return m;
}

Sequence::Sequence(const TrainingData& data, const SequenceStart& start,
                   const PhysicsParams& physics, double dt, double settle_dt, std::mt19937_64& rng)
    : data_(data),
      garment_(data.garments().at(start.garment)),
      start_(start),
      dt_(dt),
      settle_dt_(settle_dt) {
  const int length = data.sequence_length(garment_, start.motion);
  // A moving start needs the frame before it, except an evaluation start at rest (frame 0).
  const int first = start.settle || !start.training_protocol ? 0 : 1;
  if (start.frame < first || start.frame >= length) {
    throw TrainError(fmt::format("Sequence({}, {}): start frame {} outside [{}, {})", garment_.name,
                                 data.motions().at(start.motion).name, start.frame, first, length));
  }
  if (!start.training_protocol && start.settle) {
    throw TrainError(
        fmt::format("Sequence({}): a settling start needs the training protocol", garment_.name));
  }
  if (start.at_rest && start.training_protocol) {
    throw TrainError(
        fmt::format("Sequence({}): a start at rest needs training_protocol false", garment_.name));
  }
  cloth_ = std::make_unique<ClothModel>(
      ClothModel::build(garment_.rest, start.material, garment_.pinned, garment_.name));
  potential_ = std::make_unique<IncrementalPotential>(*cloth_, physics);

  data.frame_poses(start.motion, start.frame, &frames_);
  data.pose_body(frames_, &body_curr_);
  data.skin(garment_, frames_, &skin_curr_);
  if (start.settle || start.frame == 0) {
    skin_prev_ = skin_curr_;
  } else {
    std::vector<Isometry> before;
    data.frame_poses(start.motion, start.frame - 1, &before);
    data.skin(garment_, before, &skin_prev_);
  }
  std::normal_distribution<double> noise(0.0, 1.0);
  x_curr_ = skin_curr_;
  std::vector<char> pinned(static_cast<size_t>(x_curr_.rows()), 0);
  for (int v : garment_.pinned) pinned[v] = 1;
  if (start.noise > 0) {
    for (Eigen::Index v = 0; v < x_curr_.rows(); ++v) {
      for (int c = 0; c < 3; ++c) {
        const double e = start.noise * noise(rng);
        if (!pinned[v]) x_curr_(v, c) += e;  // HOOD: pinned vertices keep their place at t
      }
    }
  }
  // A moving start takes the skinned velocity; a settling start or one at rest has none (x_prev_
  // then carries the start's noise too).
  const bool moving = !start.settle && !start.at_rest;
  x_prev_ = moving ? skin_prev_ : x_curr_;
  if (moving && start.shared_noise) {
    x_prev_ += x_curr_ - skin_curr_;
  } else if (moving && start.noise > 0) {
    for (Eigen::Index v = 0; v < x_prev_.rows(); ++v) {
      for (int c = 0; c < 3; ++c) x_prev_(v, c) += start.noise * noise(rng);
    }
  }
  body_prev_ = body_curr_;
  body_next_ = body_curr_;
  skin_next_ = skin_curr_;
  if (!start.training_protocol && start.frame > 0) {
    std::vector<Isometry> before;
    data.frame_poses(start.motion, start.frame - 1, &before);
    data.pose_body(before, &body_prev_);
  }
  bvh_ = TriangleBVH(body_curr_, data.body().faces());
  grid_ = PointGrid(body_curr_, data.body_edge_radius());
}

void Sequence::prepare_step() {
  const int k = step_;
  const bool training = start_.training_protocol;
  if (k == 0 && training) {
    // Static body at the start frame; the skinned target equals the current pose.
    pin_target_ = x_curr_;
    data_.pin_targets(garment_, frames_, &pin_target_);
    dt_step_ = start_.settle ? settle_dt_ : dt_;
  } else {
    if (k > 0) {
      // Roll the window: prev <- curr, curr <- next, next <- the motion's next frame.
      body_prev_.swap(body_curr_);
      body_curr_.swap(body_next_);
      skin_prev_.swap(skin_curr_);
      skin_curr_.swap(skin_next_);
    }
    data_.frame_poses(start_.motion, start_.frame + k + (training ? 0 : 1), &frames_);
    data_.pose_body(frames_, &body_next_);
    data_.skin(garment_, frames_, &skin_next_);
    pin_target_ = x_curr_;
    data_.pin_targets(garment_, frames_, &pin_target_);
    if (k == 1 && training) {
      // After the settling step nothing moves yet: garment and body start at rest.
      body_prev_ = body_curr_;
      skin_prev_ = skin_curr_;
      x_prev_ = x_curr_;
    }
    dt_step_ = dt_;
    if (k > 0) {
      bvh_.refit(body_curr_);
      grid_.update(body_curr_);
    }
  }
  vertex_normals(body_curr_, data_.body().faces(), body_normals_);
  skin_accel_ = skin_next_ - 2.0 * skin_curr_ + skin_prev_;

  inputs_.x_prev = &x_prev_;
  inputs_.x_curr = &x_curr_;
  inputs_.pin_targets = &pin_target_;
  inputs_.dt = dt_step_;
  inputs_.body.at_t = &body_curr_;
  inputs_.body.at_next = &body_next_;
  inputs_.body.faces = &data_.body().faces();
  inputs_.body.bvh_at_t = &bvh_;
  potential_->prepare(inputs_);
  prepared_ = true;
}

void Sequence::finish_step(const Points& x_next) {
  if (!prepared_)
    throw TrainError(fmt::format("Sequence({}): finish_step without prepare_step", garment_.name));
  if (x_next.rows() != x_curr_.rows()) {
    throw TrainError(fmt::format("Sequence({}): x_next has {} rows, expected {}", garment_.name,
                                 x_next.rows(), x_curr_.rows()));
  }
  x_prev_.swap(x_curr_);
  x_curr_ = x_next;
  for (int v : garment_.pinned) x_curr_.row(v) = pin_target_.row(v);
  ++step_;
  prepared_ = false;
}

void Sequence::set_start_state(const Points& x_prev, const Points& x_curr) {
  if (step_ != 0 || prepared_) {
    throw TrainError(
        fmt::format("Sequence({}): set_start_state after the first step", garment_.name));
  }
  for (const Points* x : {&x_prev, &x_curr}) {
    if (x->rows() != x_curr_.rows() || x->cols() != 3) {
      throw TrainError(fmt::format("Sequence({}): a start state of {} x {}, expected {} x 3",
                                   garment_.name, x->rows(), x->cols(), x_curr_.rows()));
    }
    if (!x->allFinite()) {
      throw TrainError(
          fmt::format("Sequence({}): a start state that is not finite", garment_.name));
    }
  }
  x_prev_ = x_prev;
  x_curr_ = x_curr;
}

GarmentStepInput Sequence::graph_input() const {
  GarmentStepInput in;
  in.graph = &garment_.graph;
  in.x_prev = &x_prev_;
  in.x_curr = &x_curr_;
  in.pin_targets = &pin_target_;
  in.mass = &cloth_->mass;
  in.material = cloth_->material;
  in.dt = dt_step_;
  in.body_prev = &body_prev_;
  in.body_curr = &body_curr_;
  in.body_next = &body_next_;
  in.body_normals = &body_normals_;
  in.body_grid = &grid_;
  return in;
}

}  // namespace hood_cloth
