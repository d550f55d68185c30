#include "hood_cloth/ros/body_input.h"

#include <fmt/format.h>

#include <cmath>

namespace hood_cloth {
namespace {

// Appends `what` to a "; "-separated problem list.
void note(std::string& problems, const std::string& what) {
  problems += (problems.empty() ? "" : "; ") + what;
}

}  // namespace

JointStateMerger::JointStateMerger(const BodyModel& body) : body_(body) {
  const auto n = body.joints().size();
  q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  given_.assign(n, 0);
  continuous_.resize(n);
  for (size_t j = 0; j < n; ++j) continuous_[j] = body.joints()[j].type == "continuous";
}

void JointStateMerger::clear() {
  q_.setZero();
  std::fill(given_.begin(), given_.end(), 0);
}

InputCheck JointStateMerger::merge(const sensor_msgs::JointState& msg) {
  InputCheck check;
  if (msg.name.size() != msg.position.size()) {
    check.usable = false;
    check.problem = fmt::format("{} joint names but {} positions: message dropped", msg.name.size(),
                                msg.position.size());
    return check;
  }
  std::string unknown, non_finite;
  for (size_t i = 0; i < msg.name.size(); ++i) {
    const int j = body_.joint_index(msg.name[i]);
    if (j < 0) {
      unknown += (unknown.empty() ? "" : ", ") + msg.name[i];
      continue;
    }
    double v = msg.position[i];
    if (!std::isfinite(v)) {
      non_finite += (non_finite.empty() ? "" : ", ") + msg.name[i];
      continue;
    }
    const auto ju = static_cast<size_t>(j);
    if (continuous_[ju] && given_[ju]) {
      // Same angle, the representative nearest the previous value. Where the two are so far
      // apart that v - q overflows (1e308 after -1e308), the value is taken as given.
      const double unwrapped = v - 2 * M_PI * std::round((v - q_[j]) / (2 * M_PI));
      if (std::isfinite(unwrapped)) v = unwrapped;
    }
    q_[j] = v;
    given_[ju] = 1;
  }
  if (!unknown.empty()) note(check.problem, "unknown joints ignored: " + unknown);
  if (!non_finite.empty()) {
    note(check.problem, "non-finite positions ignored (last value kept): " + non_finite);
  }
  std::string missing;
  for (size_t j = 0; j < given_.size(); ++j) {
    if (!given_[j]) missing += (missing.empty() ? "" : ", ") + body_.joints()[j].name;
  }
  if (!missing.empty()) note(check.problem, "joints never given so far (held at 0): " + missing);
  return check;
}

InputCheck read_body_mesh(const BodyMesh& msg, int expected_vertices, Points& x, Triangles& faces) {
  InputCheck check;
  check.usable = false;
  const auto n = static_cast<Eigen::Index>(msg.vertices.size());
  if (msg.triangles.size() % 3 != 0) {
    check.problem = fmt::format("{} triangle indices, not a multiple of 3", msg.triangles.size());
    return check;
  }
  for (size_t k = 0; k < msg.triangles.size(); ++k) {
    if (msg.triangles[k] >= msg.vertices.size()) {
      check.problem = fmt::format("triangle {} has vertex index {}, out of range ({} vertices)",
                                  k / 3, msg.triangles[k], msg.vertices.size());
      return check;
    }
  }
  if (msg.triangles.empty() && faces.rows() == 0) {
    check.problem = "no triangles yet (the first message of a stream must carry them)";
    return check;
  }
  if (expected_vertices > 0 && n != expected_vertices) {
    check.problem = fmt::format("{} vertices, the body has {}", n, expected_vertices);
    return check;
  }
  if (faces.rows() > 0 && faces.maxCoeff() >= n) {
    // Without an expected count, a message reusing the topology may carry too few vertices.
    check.problem =
        fmt::format("{} vertices, but the body's triangles use vertex {}", n, faces.maxCoeff());
    return check;
  }
  if (!msg.triangles.empty() && faces.rows() > 0) {
    bool same = static_cast<Eigen::Index>(msg.triangles.size()) == faces.size();
    for (size_t k = 0; same && k < msg.triangles.size(); ++k) {
      same = static_cast<int>(msg.triangles[k]) == faces.data()[k];
    }
    if (!same) {
      check.problem = "the triangles changed (the body's topology must stay fixed)";
      return check;
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& p = msg.vertices[static_cast<size_t>(i)];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      check.problem = fmt::format("vertex {} is not finite", i);
      return check;
    }
  }
  if (x.rows() != n) x.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& p = msg.vertices[static_cast<size_t>(i)];
    x.row(i) << p.x, p.y, p.z;
  }
  if (faces.rows() == 0) {
    faces.resize(static_cast<Eigen::Index>(msg.triangles.size() / 3), 3);
    for (size_t k = 0; k < msg.triangles.size(); ++k) {
      faces.data()[k] = static_cast<int>(msg.triangles[k]);
    }
  }
  check.usable = true;
  return check;
}

}  // namespace hood_cloth
