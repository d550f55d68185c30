#include "hood_cloth/body/motion.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {
namespace {

void check_times(const std::string& what, const std::vector<double>& times) {
  if (times.empty()) throw Error(fmt::format("{}: no frames", what));
  for (size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i])) throw Error(fmt::format("{}: time {} is not finite", what, i));
    if (i > 0 && !(times[i] > times[i - 1])) {
      throw Error(fmt::format("{}: times not strictly increasing at frame {} ({} s after {} s)",
                              what, i, times[i], times[i - 1]));
    }
  }
}

bool finite_pose(const Isometry& pose) { return pose.matrix().allFinite(); }

// Index i and weight w such that t lies between times[i] and times[i+1] (w in [0,1]).
void bracket(const std::vector<double>& times, double t, size_t& i, double& w) {
  if (times.size() < 2 || t <= times.front()) {
    i = 0;
    w = 0;
    return;
  }
  if (t >= times.back()) {
    i = times.size() - 2;
    w = 1;
    return;
  }
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  i = static_cast<size_t>(it - times.begin()) - 1;
  w = (t - times[i]) / (times[i + 1] - times[i]);
}

Isometry interpolate(const Isometry& a, const Isometry& b, double w) {
  const Eigen::Quaterniond qa(a.rotation()), qb(b.rotation());
  Isometry out = Isometry::Identity();
  out.linear() = qa.slerp(w, qb).toRotationMatrix();
  out.translation() = (1 - w) * a.translation() + w * b.translation();
  return out;
}

}  // namespace

void JointMotion::validate() const {
  const std::string what = fmt::format("joint motion '{}'", name);
  check_times(what, times);
  if (positions.size() != times.size() || root_poses.size() != times.size()) {
    throw Error(fmt::format("{}: {} times but {} joint frames and {} root poses", what,
                            times.size(), positions.size(), root_poses.size()));
  }
  for (size_t i = 0; i < times.size(); ++i) {
    if (positions[i].size() != static_cast<Eigen::Index>(joint_names.size())) {
      throw Error(fmt::format("{}: frame {} has {} positions for {} joints", what, i,
                              positions[i].size(), joint_names.size()));
    }
    if (!positions[i].allFinite()) {
      throw Error(fmt::format("{}: frame {} has a non-finite joint position", what, i));
    }
    if (!finite_pose(root_poses[i])) {
      throw Error(fmt::format("{}: frame {} has a non-finite root pose", what, i));
    }
  }
}

void FrameMotion::validate() const {
  const std::string what = fmt::format("frame motion '{}'", name);
  check_times(what, times);
  if (poses.size() != frame_names.size()) {
    throw Error(fmt::format("{}: {} frame names but {} pose tracks", what, frame_names.size(),
                            poses.size()));
  }
  for (size_t f = 0; f < poses.size(); ++f) {
    if (poses[f].size() != times.size()) {
      throw Error(fmt::format("{}: frame '{}' has {} poses for {} times", what, frame_names[f],
                              poses[f].size(), times.size()));
    }
    for (size_t i = 0; i < poses[f].size(); ++i) {
      if (!finite_pose(poses[f][i])) {
        throw Error(
            fmt::format("{}: frame '{}' has a non-finite pose at {}", what, frame_names[f], i));
      }
    }
  }
}

void sample_motion(const JointMotion& motion, double t, Eigen::VectorXd& positions,
                   Isometry& root) {
  size_t i = 0;
  double w = 0;
  bracket(motion.times, t, i, w);
  if (motion.times.size() < 2) {
    positions = motion.positions.front();
    root = motion.root_poses.front();
    return;
  }
  positions = (1 - w) * motion.positions[i] + w * motion.positions[i + 1];
  root = interpolate(motion.root_poses[i], motion.root_poses[i + 1], w);
}

Isometry sample_frame(const FrameMotion& motion, int frame_index, double t) {
  const auto& track = motion.poses.at(static_cast<size_t>(frame_index));
  if (motion.times.size() < 2) return track.front();
  size_t i = 0;
  double w = 0;
  bracket(motion.times, t, i, w);
  return interpolate(track[i], track[i + 1], w);
}

}  // namespace hood_cloth
