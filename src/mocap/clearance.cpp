#include "hood_cloth/mocap/clearance.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {
namespace {

// Where a rule comes from, for messages.
std::string rule_name(const ClearanceRule& rule) {
  return rule.line > 0 ? fmt::format("clearance rule '{}' (line {})", rule.joint, rule.line)
                       : fmt::format("clearance rule '{}'", rule.joint);
}

// The signed distance of a rule's moving links to its obstacles, set up once: each obstacle's
// mesh in its own link frame (a BVH that never needs a refit), the moving vertices in theirs.
class ClearanceQuery {
 public:
  ClearanceQuery(const BodyModel& body, const std::vector<std::string>& links,
                 const std::vector<std::string>& obstacles, double ignore_within,
                 const std::string& what)
      : body_(body) {
    for (const std::string& name : links) {
      const int link = link_with_mesh(name, what);
      for (int v = 0; v < body.num_vertices(); ++v) {
        // Local vertices are in their link's frame, whose origin is the joint it hangs from.
        if (body.vertex_link()[static_cast<size_t>(v)] == link &&
            body.local_vertices().row(v).norm() >= ignore_within) {
          moving_.emplace_back(link, v);
        }
      }
    }
    if (moving_.empty()) {
      throw Error(fmt::format("{}: no vertex of the links is {} m or more from its joint", what,
                              ignore_within));
    }
    for (const std::string& name : obstacles) {
      const int link = link_with_mesh(name, what);
      std::vector<int> local(static_cast<size_t>(body.num_vertices()), -1);
      Points vertices(0, 3);
      std::vector<int> rows;
      for (int v = 0; v < body.num_vertices(); ++v) {
        if (body.vertex_link()[static_cast<size_t>(v)] != link) continue;
        local[static_cast<size_t>(v)] = static_cast<int>(rows.size());
        rows.push_back(v);
      }
      vertices.resize(static_cast<Eigen::Index>(rows.size()), 3);
      for (size_t i = 0; i < rows.size(); ++i)
        vertices.row(static_cast<Eigen::Index>(i)) = body.local_vertices().row(rows[i]);
      std::vector<Eigen::Index> faces;
      for (Eigen::Index f = 0; f < body.faces().rows(); ++f) {
        if (local[static_cast<size_t>(body.faces()(f, 0))] >= 0) faces.push_back(f);
      }
      Triangles tris(static_cast<Eigen::Index>(faces.size()), 3);
      for (size_t i = 0; i < faces.size(); ++i) {
        for (int k = 0; k < 3; ++k) {
          tris(static_cast<Eigen::Index>(i), k) =
              local[static_cast<size_t>(body.faces()(faces[i], k))];
        }
      }
      obstacles_.push_back({link, TriangleBVH(vertices, tris)});
    }
  }

  // Least signed distance (m) at (q, root).
  double operator()(const Eigen::VectorXd& q, const Isometry& root) {
    body_.link_poses(q, root, poses_);
    world_to_obstacle_.resize(obstacles_.size());
    for (size_t i = 0; i < obstacles_.size(); ++i)
      world_to_obstacle_[i] = poses_[static_cast<size_t>(obstacles_[i].link)].inverse();
    double least = std::numeric_limits<double>::infinity();
    for (const auto& [link, v] : moving_) {
      const Vec3 world =
          poses_[static_cast<size_t>(link)] * body_.local_vertices().row(v).transpose();
      for (size_t i = 0; i < obstacles_.size(); ++i) {
        const Obstacle& o = obstacles_[i];
        const Vec3 p = world_to_obstacle_[i] * world;
        const NearestFace near = o.bvh.nearest(p);
        if (near.face < 0) continue;
        least = std::min(least, o.bvh.face_normal(near.face).dot(p - near.point));
      }
    }
    return least;
  }

 private:
  struct Obstacle {
    int link;
    TriangleBVH bvh;
  };
  int link_with_mesh(const std::string& name, const std::string& what) const {
    const int link = body_.link_index(name);
    if (link < 0) throw Error(fmt::format("{}: the body has no link '{}'", what, name));
    if (std::find(body_.vertex_link().begin(), body_.vertex_link().end(), link) ==
        body_.vertex_link().end()) {
      throw Error(fmt::format("{}: link '{}' has no mesh", what, name));
    }
    return link;
  }

  const BodyModel& body_;
  std::vector<std::pair<int, int>> moving_;  // (link, body vertex)
  std::vector<Obstacle> obstacles_;
  std::vector<Isometry> poses_;
  std::vector<Isometry> world_to_obstacle_;  // per obstacle, inverted once per query
};

void validate(const ClearanceConfig& config) {
  if (!std::isfinite(config.margin))
    throw Error(fmt::format("clearance: margin {} is not finite", config.margin));
  if (!(config.smoothing >= 0) || !std::isfinite(config.smoothing))
    throw Error(fmt::format("clearance: smoothing {} s must be finite and >= 0", config.smoothing));
  if (!(config.max_angle > 0) || !std::isfinite(config.max_angle))
    throw Error(
        fmt::format("clearance: max_angle {} rad must be finite and > 0", config.max_angle));
  for (const ClearanceRule& rule : config.rules) {
    if (rule.direction != 1.0 && rule.direction != -1.0)
      throw Error(fmt::format("{}: direction must be 1 or -1", rule_name(rule)));
    if (rule.links.empty() || rule.obstacles.empty())
      throw Error(fmt::format("{}: links and obstacles must not be empty", rule_name(rule)));
    if (!(rule.ignore_within >= 0) || !std::isfinite(rule.ignore_within))
      throw Error(fmt::format("{}: ignore_within {} m must be finite and >= 0", rule_name(rule),
                              rule.ignore_within));
    if (std::isinf(rule.margin))
      throw Error(fmt::format("{}: margin {} is not finite", rule_name(rule), rule.margin));
  }
}

// The least correction c in [0, c_max] with clear(c) >= margin, to within 1 mrad. When none
// reaches it, the coarse sample with the largest clearance if that closes at least half of the
// shortfall, else 0: turning the joint all the way would fling the limb for next to nothing
// where the joint cannot separate the links (a forearm resting on a raised thigh).
template <typename Clear>
double least_correction(Clear&& clear, double margin, double c_max) {
  const double start = clear(0.0);
  if (start >= margin) return 0.0;
  double best_c = 0.0, best = start;
  constexpr double kStep = 0.05;  // rad: coarse search, then bisection
  double below = 0.0;
  for (double c = std::min(kStep, c_max);; c = std::min(c + kStep, c_max)) {
    const double value = clear(c);
    if (value >= margin) {
      double above = c;
      while (above - below > 1e-3) {
        const double mid = 0.5 * (below + above);
        (clear(mid) >= margin ? above : below) = mid;
      }
      return above;
    }
    if (value > best) {
      best = value;
      best_c = c;
    }
    if (c >= c_max) return best - start >= 0.5 * (margin - start) ? best_c : 0.0;
    below = c;
  }
}

}  // namespace

double link_clearance(const BodyModel& body, const std::vector<std::string>& links,
                      const std::vector<std::string>& obstacles, const Eigen::VectorXd& q,
                      const Isometry& root, double ignore_within) {
  ClearanceQuery query(body, links, obstacles, ignore_within, "link_clearance");
  return query(q, root);
}

std::vector<ClearanceStats> keep_links_clear(const BodyModel& body, const ClearanceConfig& config,
                                             JointMotion& motion) {
  validate(config);
  motion.validate();
  std::vector<ClearanceStats> all;
  const int frames = motion.num_frames();
  // Motion positions in the body's joint order (joints the motion lacks stay 0).
  std::vector<int> body_of_motion(motion.joint_names.size());
  for (size_t i = 0; i < motion.joint_names.size(); ++i)
    body_of_motion[i] = body.joint_index(motion.joint_names[i]);
  auto body_q = [&](int frame) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size()));
    const Eigen::VectorXd& p = motion.positions[static_cast<size_t>(frame)];
    for (size_t i = 0; i < body_of_motion.size(); ++i)
      if (body_of_motion[i] >= 0) q[body_of_motion[i]] = p[static_cast<Eigen::Index>(i)];
    return q;
  };
  const double rate =
      frames > 1 ? (frames - 1) / (motion.times.back() - motion.times.front()) : motion.rate_hz;
  const int half = static_cast<int>(std::lround(config.smoothing * rate));

  for (const ClearanceRule& rule : config.rules) {
    const std::string what = rule_name(rule);
    const int joint = body.joint_index(rule.joint);
    if (joint < 0)
      throw Error(fmt::format("{}: the body has no movable joint '{}'", what, rule.joint));
    const auto in_motion =
        std::find(motion.joint_names.begin(), motion.joint_names.end(), rule.joint);
    if (in_motion == motion.joint_names.end()) {
      throw Error(fmt::format("{}: motion '{}' has no joint '{}'", what, motion.name, rule.joint));
    }
    const auto column = static_cast<Eigen::Index>(in_motion - motion.joint_names.begin());
    const BodyJoint& limits = body.joints()[static_cast<size_t>(joint)];
    ClearanceQuery clear(body, rule.links, rule.obstacles, rule.ignore_within, what);
    const double margin = std::isnan(rule.margin) ? config.margin : rule.margin;

    ClearanceStats stats;
    stats.joint = rule.joint;
    stats.min_clearance_before = std::numeric_limits<double>::infinity();
    std::vector<double> need(static_cast<size_t>(frames), 0.0);
    for (int f = 0; f < frames; ++f) {
      Eigen::VectorXd q = body_q(f);
      const double q0 = q[joint];
      const Isometry& root = motion.root_poses[static_cast<size_t>(f)];
      const double room = rule.direction > 0 ? limits.upper - q0 : q0 - limits.lower;
      const double c_max = std::clamp(room, 0.0, config.max_angle);
      auto at = [&](double c) {
        q[joint] = q0 + rule.direction * c;
        return clear(q, root);
      };
      stats.min_clearance_before = std::min(stats.min_clearance_before, at(0.0));
      need[static_cast<size_t>(f)] = least_correction(at, margin, c_max);
    }
    // Running maximum, then moving average, both over +-half frames: the result is at least
    // each frame's own need (every window that averages frame f holds a maximum over f).
    std::vector<double> peak(need.size()), smooth(need.size());
    for (int f = 0; f < frames; ++f) {
      const int a = std::max(0, f - half), b = std::min(frames - 1, f + half);
      peak[static_cast<size_t>(f)] = *std::max_element(need.begin() + a, need.begin() + b + 1);
    }
    for (int f = 0; f < frames; ++f) {
      const int a = std::max(0, f - half), b = std::min(frames - 1, f + half);
      double sum = 0;
      for (int k = a; k <= b; ++k) sum += peak[static_cast<size_t>(k)];
      smooth[static_cast<size_t>(f)] = sum / (b - a + 1);
    }
    stats.min_clearance_after = std::numeric_limits<double>::infinity();
    for (int f = 0; f < frames; ++f) {
      double& value = motion.positions[static_cast<size_t>(f)][column];
      const double corrected = std::clamp(value + rule.direction * smooth[static_cast<size_t>(f)],
                                          limits.lower, limits.upper);
      if (corrected != value) ++stats.frames_corrected;
      stats.max_correction = std::max(stats.max_correction, std::abs(corrected - value));
      value = corrected;
      stats.min_clearance_after = std::min(
          stats.min_clearance_after, clear(body_q(f), motion.root_poses[static_cast<size_t>(f)]));
    }
    all.push_back(stats);
  }
  return all;
}

}  // namespace hood_cloth
