#include "hood_cloth/mocap/retarget.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace hood_cloth {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Gauss-Newton on a joint chain: iterations and the step below which it has converged.
constexpr int kMaxIterations = 60;
constexpr double kStepTolerance = 1e-12;
// Largest step (rad) per iteration, so a far-off warm start does not overshoot into another
// Euler branch.
constexpr double kMaxStep = 0.5;

double sinc(double x) {
  if (std::abs(x) < 1e-9) return 1.0;
  const double px = kPi * x;
  return std::sin(px) / px;
}

// Rotation taking `from` to `to` (primary, exact) and, when lateral vectors are given, the
// component of `from_lateral` across `from` to that of `to_lateral` across `to` (TRIAD).
Mat3 align_directions(const Vec3& from, const Vec3& to, const Vec3* from_lateral,
                      const Vec3* to_lateral) {
  if (from_lateral == nullptr) {
    return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
  }
  auto frame = [](const Vec3& primary, const Vec3& lateral) {
    Mat3 f;
    f.col(0) = primary.normalized();
    f.col(1) = primary.cross(lateral).normalized();
    f.col(2) = f.col(0).cross(f.col(1));
    return f;
  };
  return frame(to, *to_lateral) * frame(from, *from_lateral).transpose();
}

double smootherstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (u * (6 * u - 15) + 10);
}

}  // namespace

Retargeter::Retargeter(const BvhClip& skeleton, const KinematicTree& body, RetargetMap map)
    : body_(body), map_(std::move(map)) {
  skeleton_source_ = skeleton.source;
  for (const BvhJoint& j : skeleton.joints) skeleton_names_.push_back(j.name);
  const std::string& src = map_.source;
  auto bvh_joint = [&](const std::string& name, int line) {
    const int i = skeleton.joint_index(name);
    if (i < 0) {
      throw RetargetError(
          fmt::format("{}:{}: BVH joint '{}' is not in {}", src, line, name, skeleton.source));
    }
    return i;
  };
  auto urdf_link = [&](const std::string& name, int line) {
    const int i = body_.link_index(name);
    if (i < 0) {
      throw RetargetError(
          fmt::format("{}:{}: URDF link '{}' is not in body '{}'", src, line, name, body_.name()));
    }
    return i;
  };
  if (!(map_.bvh_units > 0) || !std::isfinite(map_.bvh_units)) {
    throw RetargetError(fmt::format("{}: bvh units must be finite and > 0", src));
  }

  // The bones: root first, then in topological order of their links (links are depth-first,
  // so by link index), each with its chain up to the nearest mapped ancestor.
  std::vector<const RetargetBone*> specs{&map_.root};
  for (const RetargetBone& b : map_.bones) specs.push_back(&b);
  std::vector<int> bone_of_link(body_.links().size(), -1);
  for (size_t i = 0; i < specs.size(); ++i) {
    const RetargetBone& spec = *specs[i];
    Bone bone;
    bone.spec = static_cast<int>(i);
    bone.twist_weight = spec.twist_weight;
    bone.link = urdf_link(spec.link, spec.line);
    bone.bvh = bvh_joint(spec.bvh, spec.line);
    if (i == 0 && bone.link != 0) {
      throw RetargetError(
          fmt::format("{}:{}: the root maps to link '{}', but the root link of "
                      "body '{}' is '{}'",
                      src, spec.line, spec.link, body_.name(), body_.links().front().name));
    }
    if (i > 0 && bone.link == 0) {
      throw RetargetError(fmt::format("{}:{}: link '{}' is the root link: map it under 'root'", src,
                                      spec.line, spec.link));
    }
    if (bone_of_link[static_cast<size_t>(bone.link)] >= 0) {
      throw RetargetError(
          fmt::format("{}:{}: link '{}' is mapped twice", src, spec.line, spec.link));
    }
    bone_of_link[static_cast<size_t>(bone.link)] = static_cast<int>(i);
    bones_.push_back(bone);
  }
  std::sort(bones_.begin() + 1, bones_.end(),
            [](const Bone& a, const Bone& b) { return a.link < b.link; });
  for (size_t i = 0; i < bones_.size(); ++i) {
    bone_of_link[static_cast<size_t>(bones_[i].link)] = static_cast<int>(i);
  }
  for (size_t i = 1; i < bones_.size(); ++i) {
    Bone& bone = bones_[i];
    int l = bone.link;
    do {
      bone.chain.push_back(l);
      l = body_.links()[static_cast<size_t>(l)].parent;
    } while (bone_of_link[static_cast<size_t>(l)] < 0);
    bone.parent_bone = bone_of_link[static_cast<size_t>(l)];
    std::reverse(bone.chain.begin(), bone.chain.end());
  }

  // Rest poses: BVH with all channels zero (in body axes and metres), URDF at q = 0 with the
  // root link unrotated at the origin.
  std::vector<Isometry> bvh_rest;
  skeleton.world_transforms(-1, bvh_rest);
  const Mat3& axes = map_.bvh_to_body;
  auto bvh_rest_position = [&](int joint) {
    return Vec3(map_.bvh_units * (axes * bvh_rest[static_cast<size_t>(joint)].translation()));
  };
  std::vector<Isometry> urdf_rest;
  body_.link_poses(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body_.joints().size())),
                   Isometry::Identity(), urdf_rest);
  auto urdf_rest_position = [&](int link) {
    return urdf_rest[static_cast<size_t>(link)].translation();
  };

  // Alignments, parents before children (a bone without its own twist reference keeps its
  // parent's).
  std::vector<Mat3> s_of_bone(bones_.size(), Mat3::Identity());
  for (size_t i = 0; i < bones_.size(); ++i) {
    Bone& bone = bones_[i];
    const RetargetBone& spec =
        bone.spec == 0 ? map_.root : map_.bones[static_cast<size_t>(bone.spec - 1)];
    const Vec3 bvh_dir =
        bvh_rest_position(bvh_joint(spec.bvh_tip, spec.line)) - bvh_rest_position(bone.bvh);
    if (bvh_dir.norm() < 1e-9) {
      throw RetargetError(
          fmt::format("{}:{}: BVH joint '{}' and its tip '{}' coincide in the "
                      "rest pose: no bone direction",
                      src, spec.line, spec.bvh, spec.bvh_tip));
    }
    const Mat3 link_rest = urdf_rest[static_cast<size_t>(bone.link)].linear();
    const Vec3 link_dir = spec.link_tip.empty()
                              ? Vec3(link_rest * spec.link_direction)
                              : Vec3(urdf_rest_position(urdf_link(spec.link_tip, spec.line)) -
                                     urdf_rest_position(bone.link));
    if (link_dir.norm() < 1e-9) {
      throw RetargetError(
          fmt::format("{}:{}: link '{}' has no rest direction (its tip coincides "
                      "with it, or link_direction is zero)",
                      src, spec.line, spec.link));
    }
    bool twisted = false;
    Vec3 bvh_ref, link_ref;
    if (!spec.bvh_lateral.empty()) {
      bvh_ref = bvh_rest_position(bvh_joint(spec.bvh_lateral[1], spec.line)) -
                bvh_rest_position(bvh_joint(spec.bvh_lateral[0], spec.line));
      link_ref = urdf_rest_position(urdf_link(spec.link_lateral[1], spec.line)) -
                 urdf_rest_position(urdf_link(spec.link_lateral[0], spec.line));
      twisted = true;
    } else if (!spec.hinge.empty()) {
      const int hinge = bvh_joint(spec.hinge, spec.line);
      bvh_ref = hinge_axis(skeleton, hinge, spec.line);
      link_ref = urdf_hinge_axis(hinge, spec.hinge, urdf_rest, spec.line);
      twisted = true;
    }
    Mat3 s;
    if (twisted) {
      if (bvh_ref.cross(bvh_dir).norm() < 1e-3 * bvh_ref.norm() * bvh_dir.norm() ||
          link_ref.cross(link_dir).norm() < 1e-3 * link_ref.norm() * link_dir.norm()) {
        throw RetargetError(
            fmt::format("{}:{}: bone '{}': the twist reference (lateral or "
                        "hinge) is parallel to the bone, or zero",
                        src, spec.line, spec.link));
      }
      s = align_directions(bvh_dir, link_dir, &bvh_ref, &link_ref);
    } else {
      const Mat3 parent =
          i == 0 ? Mat3::Identity() : s_of_bone[static_cast<size_t>(bone.parent_bone)];
      s = align_directions(parent * bvh_dir, link_dir, nullptr, nullptr) * parent;
    }
    s_of_bone[i] = s;
    bone.align = s.transpose() * link_rest;
    bone.direction = (link_rest.transpose() * link_dir).normalized();
  }

  // Effective limits.
  const auto n = static_cast<Eigen::Index>(body_.joints().size());
  lower_.resize(n);
  upper_.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    lower_[j] = body_.joints()[static_cast<size_t>(j)].lower;
    upper_[j] = body_.joints()[static_cast<size_t>(j)].upper;
  }
  for (const auto& [name, range] : map_.limits) {
    const int j = body_.joint_index(name);
    if (j < 0) {
      throw RetargetError(fmt::format("{}: limits: joint '{}' is not a movable joint of body '{}'",
                                      src, name, body_.name()));
    }
    lower_[j] = std::max(lower_[j], range.first);
    upper_[j] = std::min(upper_[j], range.second);
    if (!(lower_[j] <= upper_[j])) {
      throw RetargetError(fmt::format(
          "{}: limits: joint '{}': [{}, {}] does not overlap the URDF "
          "range [{}, {}]",
          src, name, range.first, range.second, body_.joints()[static_cast<size_t>(j)].lower,
          body_.joints()[static_cast<size_t>(j)].upper));
    }
  }

  // Root translation scale from leg lengths.
  if (!map_.scale_bvh.empty()) {
    double bvh_length = 0, urdf_length = 0;
    for (int j = bvh_joint(map_.scale_bvh, 0); j != bones_.front().bvh;
         j = skeleton.joints[static_cast<size_t>(j)].parent) {
      if (j < 0) {
        throw RetargetError(
            fmt::format("{}: scale_reference: BVH joint '{}' is not below the "
                        "root joint '{}'",
                        src, map_.scale_bvh, map_.root.bvh));
      }
      bvh_length += map_.bvh_units * skeleton.joints[static_cast<size_t>(j)].offset.norm();
    }
    for (int l = urdf_link(map_.scale_link, 0); l > 0;
         l = body_.links()[static_cast<size_t>(l)].parent) {
      urdf_length += body_.links()[static_cast<size_t>(l)].origin.translation().norm();
    }
    if (!(bvh_length > 0) || !(urdf_length > 0)) {
      throw RetargetError(fmt::format("{}: scale_reference: zero leg length", src));
    }
    root_scale_ = urdf_length / bvh_length;
  } else {
    root_scale_ = map_.root_scale;
  }
  for (const SolePoint& p : map_.sole_points) soles_.emplace_back(urdf_link(p.link, 0), p.point);
}

Vec3 Retargeter::hinge_axis(const BvhClip& skeleton, int joint, int line) const {
  // Principal axis of the joint's local rotation vectors (angle * axis, in its parent's frame,
  // which is the world frame at rest): the dominant eigenvector of their scatter.
  Mat3 scatter = Mat3::Zero();
  Vec3 sum = Vec3::Zero();
  const Mat3& axes = map_.bvh_to_body;
  for (int f = 0; f < skeleton.num_frames(); ++f) {
    const Eigen::AngleAxisd r(
        Mat3(axes * skeleton.local_transform(joint, f).linear() * axes.transpose()));
    const Vec3 v = r.angle() * r.axis();
    scatter += v * v.transpose();
    sum += v;
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);
  const std::string& name = skeleton.joints[static_cast<size_t>(joint)].name;
  if (skeleton.num_frames() == 0 || !(eig.eigenvalues()[2] > 1e-12 * skeleton.num_frames())) {
    throw RetargetError(
        fmt::format("{}:{}: hinge: BVH joint '{}' does not rotate in {}: no "
                    "axis to estimate",
                    map_.source, line, name, skeleton.source));
  }
  const Vec3 axis = eig.eigenvectors().col(2);
  return sum.dot(axis) < 0 ? Vec3(-axis) : axis;
}

Vec3 Retargeter::urdf_hinge_axis(int bvh_joint, const std::string& name,
                                 const std::vector<Isometry>& urdf_rest, int line) const {
  for (const Bone& b : bones_) {
    if (b.bvh != bvh_joint) continue;
    int joint = -1, link = -1, count = 0;
    for (const int l : b.chain) {
      const auto& entry = body_.links()[static_cast<size_t>(l)];
      if (entry.joint >= 0 && !entry.prismatic) {
        joint = entry.joint;
        link = l;
        ++count;
      }
    }
    if (count != 1) {
      throw RetargetError(fmt::format(
          "{}:{}: hinge: BVH joint '{}' drives link '{}' through {} "
          "URDF joints; a hinge needs exactly one",
          map_.source, line, name, body_.links()[static_cast<size_t>(b.link)].name, count));
    }
    const BodyJoint& j = body_.joints()[static_cast<size_t>(joint)];
    const double middle = std::isfinite(j.lower + j.upper) ? 0.5 * (j.lower + j.upper) : 0.0;
    const Vec3 axis = urdf_rest[static_cast<size_t>(link)].linear() *
                      body_.links()[static_cast<size_t>(link)].axis;
    return middle < 0 ? Vec3(-axis) : axis;
  }
  throw RetargetError(
      fmt::format("{}:{}: hinge: no bone maps BVH joint '{}' (a hinge must be "
                  "the 'bvh' of a bone)",
                  map_.source, line, name));
}

void Retargeter::solve_frame(const BvhClip& clip, int frame, Eigen::VectorXd& q, Isometry& root,
                             std::vector<double>* misfit,
                             std::vector<double>* direction_misfit) const {
  if (clip.joints.size() != skeleton_names_.size()) {
    throw RetargetError(fmt::format("{}: {} joints, but the retargeter was made for {} ({})",
                                    clip.source, clip.joints.size(), skeleton_names_.size(),
                                    skeleton_source_));
  }
  const auto n = static_cast<Eigen::Index>(body_.joints().size());
  if (q.size() != n) q = Eigen::VectorXd::Zero(n);
  thread_local std::vector<Isometry> world;
  clip.world_transforms(frame, world);
  const Mat3& axes = map_.bvh_to_body;
  auto world_rotation = [&](int joint) {
    return Mat3(axes * world[static_cast<size_t>(joint)].linear() * axes.transpose());
  };
  if (misfit) misfit->assign(bones_.size(), 0.0);
  if (direction_misfit) direction_misfit->assign(bones_.size(), 0.0);

  thread_local std::vector<Mat3> achieved;
  achieved.resize(bones_.size());
  const Bone& root_bone = bones_.front();
  achieved[0] = world_rotation(root_bone.bvh) * root_bone.align;
  root = Isometry::Identity();
  root.linear() = achieved[0];
  root.translation() = root_scale_ * map_.bvh_units *
                       (axes * world[static_cast<size_t>(root_bone.bvh)].translation());

  const auto& links = body_.links();
  for (size_t b = 1; b < bones_.size(); ++b) {
    const Bone& bone = bones_[b];
    const Mat3 target = world_rotation(bone.bvh) * bone.align;
    const double twist_weight = bone.twist_weight;
    const Mat3& base = achieved[static_cast<size_t>(bone.parent_bone)];
    // Movable revolute joints of the chain (prismatic ones do not rotate: they keep their value).
    thread_local std::vector<int> dofs;
    dofs.clear();
    for (const int l : bone.chain) {
      const auto& link = links[static_cast<size_t>(l)];
      if (link.joint >= 0 && !link.prismatic) dofs.push_back(link.joint);
    }
    const auto m = static_cast<Eigen::Index>(dofs.size());
    Eigen::MatrixXd jac(3, m);
    Mat3 r;
    Vec3 err;
    for (int it = 0; it <= kMaxIterations; ++it) {
      r = base;
      Eigen::Index col = 0;
      for (const int l : bone.chain) {
        const auto& link = links[static_cast<size_t>(l)];
        r = r * link.origin.linear();
        if (link.joint >= 0 && !link.prismatic) {
          jac.col(col++) = r * link.axis;
          r = r * Eigen::AngleAxisd(q[link.joint], link.axis).toRotationMatrix();
        }
      }
      const Eigen::AngleAxisd e(target * r.transpose());
      err = e.angle() * e.axis();
      if (m == 0 || it == kMaxIterations || err.norm() < 1e-12) break;
      // Twist weighting: scale the error and the Jacobian along the current bone direction.
      const Vec3 u = r * bone.direction;
      const Mat3 weight = Mat3::Identity() - (1 - twist_weight) * u * u.transpose();
      const Vec3 werr = weight * err;
      const Eigen::MatrixXd wjac = weight * jac;
      // Active set: a joint at a limit that the error pushes further out stays there.
      const Eigen::VectorXd grad = wjac.transpose() * werr;
      std::vector<Eigen::Index> free;
      for (Eigen::Index k = 0; k < m; ++k) {
        const int j = dofs[static_cast<size_t>(k)];
        const bool pinned =
            (q[j] <= lower_[j] && grad[k] < 0) || (q[j] >= upper_[j] && grad[k] > 0);
        if (!pinned) free.push_back(k);
      }
      if (free.empty()) break;
      Eigen::MatrixXd jf(3, static_cast<Eigen::Index>(free.size()));
      for (size_t k = 0; k < free.size(); ++k)
        jf.col(static_cast<Eigen::Index>(k)) = wjac.col(free[k]);
      // Damped normal equations: well-posed in gimbal lock and for chains of more than 3 axes.
      Eigen::MatrixXd h = jf.transpose() * jf;
      h.diagonal().array() += 1e-9;
      Eigen::VectorXd step = h.ldlt().solve(jf.transpose() * werr);
      const double size = step.cwiseAbs().maxCoeff();
      if (size > kMaxStep) step *= kMaxStep / size;
      double moved = 0;
      for (size_t k = 0; k < free.size(); ++k) {
        const int j = dofs[static_cast<size_t>(free[k])];
        const double v =
            std::clamp(q[j] + step[static_cast<Eigen::Index>(k)], lower_[j], upper_[j]);
        moved = std::max(moved, std::abs(v - q[j]));
        q[j] = v;
      }
      if (moved < kStepTolerance) break;
    }
    achieved[b] = r;
    if (misfit) (*misfit)[b] = Eigen::AngleAxisd(target * r.transpose()).angle();
    if (direction_misfit) {
      const Vec3 a = r * bone.direction, t = target * bone.direction;
      (*direction_misfit)[b] = std::atan2(a.cross(t).norm(), a.dot(t));
    }
  }
}

std::vector<double> Retargeter::sole_heights(const std::vector<Eigen::VectorXd>& q,
                                             const std::vector<Isometry>& roots) const {
  std::vector<double> heights;
  if (soles_.empty()) return heights;
  std::vector<Isometry> poses;
  for (size_t f = 0; f < q.size(); ++f) {
    body_.link_poses(q[f], roots[f], poses);
    double lowest = std::numeric_limits<double>::infinity();
    for (const auto& [link, point] : soles_) {
      lowest = std::min(lowest, (poses[static_cast<size_t>(link)] * point).z());
    }
    heights.push_back(lowest);
  }
  return heights;
}

JointMotion Retargeter::retarget(const BvhClip& clip, const RetargetOptions& options,
                                 RetargetStats* stats, const RetargetProgress& progress) const {
  const std::string what = clip.source;
  if (!(options.rate_hz > 0) || !std::isfinite(options.rate_hz)) {
    throw RetargetError(
        fmt::format("{}: output rate must be finite and > 0, got {}", what, options.rate_hz));
  }
  if (!(options.lead_in >= 0) || !std::isfinite(options.lead_in)) {
    throw RetargetError(
        fmt::format("{}: lead-in must be finite and >= 0, got {}", what, options.lead_in));
  }
  if (!(options.start >= 0) || !std::isfinite(options.start) || !(options.duration > 0)) {
    throw RetargetError(fmt::format("{}: start must be >= 0 and duration > 0 (got {} s, {} s)",
                                    what, options.start, options.duration));
  }
  bool same = clip.joints.size() == skeleton_names_.size();
  for (size_t i = 0; same && i < clip.joints.size(); ++i)
    same = clip.joints[i].name == skeleton_names_[i];
  if (!same) {
    throw RetargetError(
        fmt::format("{}: its skeleton differs from {}, which the retargeter was "
                    "made for",
                    what, skeleton_source_));
  }
  if (clip.num_frames() == 0) throw RetargetError(fmt::format("{}: the clip has no frames", what));
  const double dt = clip.frame_time;
  const double clip_end = (clip.num_frames() - 1) * dt;
  if (options.start > clip_end + 1e-6) {
    throw RetargetError(
        fmt::format("{}: start {} s is past the clip's end ({} s)", what, options.start, clip_end));
  }
  const double end = std::min(clip_end, options.start + options.duration);

  // Output times within the clip, and the capture frames the filter reaches from them.
  // A microsecond of slack: BVH files round their frame time (0.008333 s for 120 Hz).
  std::vector<double> times;
  for (long k = 0;; ++k) {
    const double t = options.start + static_cast<double>(k) / options.rate_hz;
    if (t > end + 1e-6) break;
    times.push_back(std::min(t, clip_end));
  }
  const double width = 3.0 * std::max(1.0 / options.rate_hz, dt);
  const int first = std::max(0, static_cast<int>(std::floor((options.start - width) / dt)));
  const int last = std::min(clip.num_frames() - 1, static_cast<int>(std::ceil((end + width) / dt)));
  const int count = last - first + 1;

  const auto n = static_cast<Eigen::Index>(body_.joints().size());
  std::vector<Eigen::VectorXd> q(static_cast<size_t>(count));
  std::vector<Isometry> roots(static_cast<size_t>(count));
  std::vector<double> misfit, direction;
  std::vector<double> misfit_sum(bones_.size(), 0.0), misfit_max(bones_.size(), 0.0);
  std::vector<double> direction_sum(bones_.size(), 0.0), direction_max(bones_.size(), 0.0);
  Eigen::VectorXd at_limit = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd warm = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < count; ++i) {
    solve_frame(clip, first + i, warm, roots[static_cast<size_t>(i)], &misfit, &direction);
    q[static_cast<size_t>(i)] = warm;
    for (size_t b = 0; b < bones_.size(); ++b) {
      misfit_sum[b] += misfit[b];
      misfit_max[b] = std::max(misfit_max[b], misfit[b]);
      direction_sum[b] += direction[b];
      direction_max[b] = std::max(direction_max[b], direction[b]);
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      if (warm[j] <= lower_[j] || warm[j] >= upper_[j]) at_limit[j] += 1;
    }
    if (progress) progress(i + 1, count);
  }

  // Start alignment and floor, one rigid correction of the whole clip.
  Isometry correction = Isometry::Identity();
  if (map_.align_start) {
    const int s =
        std::clamp(static_cast<int>(std::lround(options.start / dt)) - first, 0, count - 1);
    const Isometry& r0 = roots[static_cast<size_t>(s)];
    const Vec3 forward = r0.linear().col(0);
    const double heading = std::atan2(forward.y(), forward.x());
    correction.linear() = Eigen::AngleAxisd(-heading, Vec3::UnitZ()).toRotationMatrix();
    Vec3 shift = correction.linear() * r0.translation();
    shift.z() = 0;
    correction.translation() = -shift;
  }
  for (Isometry& r : roots) r = correction * r;
  double lift = map_.floor_offset;
  if (map_.floor_auto && !soles_.empty()) {
    std::vector<double> h = sole_heights(q, roots);
    // Only the frames inside the selected window count.
    std::vector<double> window;
    for (int i = 0; i < count; ++i) {
      const double t = (first + i) * dt;
      if (t >= options.start - 1e-6 && t <= end + 1e-6) window.push_back(h[static_cast<size_t>(i)]);
    }
    std::nth_element(window.begin(), window.begin() + static_cast<long>(window.size() / 2),
                     window.end());
    lift -= window[window.size() / 2];
  }
  for (Isometry& r : roots) r.translation().z() += lift;

  // Resample joints, root position and root quaternion (kept in one hemisphere) together.
  std::vector<Eigen::VectorXd> packed(static_cast<size_t>(count));
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  for (int i = 0; i < count; ++i) {
    Eigen::Quaterniond rq(roots[static_cast<size_t>(i)].linear());
    if (i > 0 && rq.dot(previous) < 0) rq.coeffs() *= -1;
    previous = rq;
    Eigen::VectorXd v(n + 7);
    v << q[static_cast<size_t>(i)], roots[static_cast<size_t>(i)].translation(), rq.w(), rq.x(),
        rq.y(), rq.z();
    packed[static_cast<size_t>(i)] = v;
  }
  std::vector<double> local_times(times.size());
  for (size_t k = 0; k < times.size(); ++k) local_times[k] = times[k] - first * dt;
  const std::vector<Eigen::VectorXd> resampled =
      lanczos_resample(packed, clip.rate_hz(), options.rate_hz, local_times);

  JointMotion motion;
  motion.name = std::filesystem::path(clip.source).stem().string();
  motion.rate_hz = options.rate_hz;
  motion.start_stamp = options.start_stamp;
  motion.joint_names = body_.joint_names();
  const int lead = static_cast<int>(std::ceil(options.lead_in * options.rate_hz - 1e-9));
  std::vector<Eigen::VectorXd> out_q;
  std::vector<Isometry> out_root;
  for (const Eigen::VectorXd& v : resampled) {
    out_q.push_back(v.head(n).cwiseMax(lower_).cwiseMin(upper_));
    Isometry r = Isometry::Identity();
    r.translation() = v.segment<3>(n);
    r.linear() =
        Eigen::Quaterniond(v[n + 3], v[n + 4], v[n + 5], v[n + 6]).normalized().toRotationMatrix();
    out_root.push_back(r);
  }
  // Lead-in: a smootherstep (zero velocity and acceleration at both ends) from the rest pose.
  const Eigen::Quaterniond rest_rotation(map_.rest_root.linear());
  const Eigen::Quaterniond first_rotation(out_root.front().linear());
  for (int k = 0; k < lead; ++k) {
    const double s = smootherstep(static_cast<double>(k) / lead);
    Isometry r = Isometry::Identity();
    r.linear() = rest_rotation.slerp(s, first_rotation).toRotationMatrix();
    r.translation() = (1 - s) * map_.rest_root.translation() + s * out_root.front().translation();
    motion.positions.push_back(s * out_q.front());
    motion.root_poses.push_back(r);
  }
  motion.positions.insert(motion.positions.end(), out_q.begin(), out_q.end());
  motion.root_poses.insert(motion.root_poses.end(), out_root.begin(), out_root.end());
  for (size_t k = 0; k < motion.positions.size(); ++k) {
    motion.times.push_back(static_cast<double>(k) / options.rate_hz);
  }
  motion.validate();

  if (stats) {
    RetargetStats& s = *stats;
    s = RetargetStats{};
    s.capture_frames = count;
    s.output_frames = motion.num_frames();
    s.lead_in_frames = lead;
    s.root_scale = root_scale_;
    s.floor_lift = lift;
    std::vector<bool> on_chain(static_cast<size_t>(n), false);
    for (const Bone& b : bones_) {
      for (const int l : b.chain) {
        const int j = body_.links()[static_cast<size_t>(l)].joint;
        if (j >= 0) on_chain[static_cast<size_t>(j)] = true;
      }
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!on_chain[static_cast<size_t>(j)])
        s.unmapped_joints.push_back(body_.joints()[static_cast<size_t>(j)].name);
    }
    for (size_t b = 0; b < bones_.size(); ++b) {
      s.bone_links.push_back(body_.links()[static_cast<size_t>(bones_[b].link)].name);
      s.bone_mean_misfit.push_back(misfit_sum[b] / count);
      s.bone_max_misfit.push_back(misfit_max[b]);
      s.bone_mean_direction_misfit.push_back(direction_sum[b] / count);
      s.bone_max_direction_misfit.push_back(direction_max[b]);
    }
    s.at_limit_fraction.resize(static_cast<size_t>(n));
    s.max_speed.assign(static_cast<size_t>(n), 0.0);
    s.max_speed_time.assign(static_cast<size_t>(n), 0.0);
    for (Eigen::Index j = 0; j < n; ++j)
      s.at_limit_fraction[static_cast<size_t>(j)] = at_limit[j] / count;
    for (size_t k = 1; k < motion.positions.size(); ++k) {
      const Eigen::VectorXd v = (motion.positions[k] - motion.positions[k - 1]) * options.rate_hz;
      for (Eigen::Index j = 0; j < n; ++j) {
        const auto i = static_cast<size_t>(j);
        if (std::abs(v[j]) > s.max_speed[i]) {
          s.max_speed[i] = std::abs(v[j]);
          s.max_speed_time[i] = motion.times[k];
        }
      }
    }
    const std::vector<double> h = sole_heights(out_q, out_root);
    if (!h.empty()) {
      s.sole_min = *std::min_element(h.begin(), h.end());
      s.sole_max = *std::max_element(h.begin(), h.end());
    }
  }
  return motion;
}

std::vector<Eigen::VectorXd> lanczos_resample(const std::vector<Eigen::VectorXd>& samples,
                                              double in_rate, double out_rate,
                                              const std::vector<double>& times) {
  if (samples.empty()) throw Error("lanczos_resample: no samples");
  if (!(in_rate > 0) || !(out_rate > 0) || !std::isfinite(in_rate) || !std::isfinite(out_rate)) {
    throw Error(fmt::format("lanczos_resample: rates must be finite and > 0 (got {} Hz, {} Hz)",
                            in_rate, out_rate));
  }
  const Eigen::Index size = samples.front().size();
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].size() != size) {
      throw Error(fmt::format("lanczos_resample: sample {} has {} values, sample 0 has {}", i,
                              samples[i].size(), size));
    }
  }
  constexpr double kLobes = 3.0;
  const double scale = std::max(1.0 / out_rate, 1.0 / in_rate);  // T of the kernel, s
  const long last = static_cast<long>(samples.size()) - 1;
  // Beyond the ends the signal is continued by point reflection about the end sample
  // (x[-i] = 2 x[0] - x[i]), which keeps its slope: a one-sided kernel would bias a moving
  // signal towards its interior values.
  Eigen::VectorXd value(size);
  auto sample = [&](long i) -> const Eigen::VectorXd& {
    if (i >= 0 && i <= last) return samples[static_cast<size_t>(i)];
    const bool before = i < 0;
    const long end = before ? 0 : last;
    const long mirror = std::clamp(2 * end - i, 0L, last);
    value = 2 * samples[static_cast<size_t>(end)] - samples[static_cast<size_t>(mirror)];
    return value;
  };
  std::vector<Eigen::VectorXd> out;
  out.reserve(times.size());
  for (const double t : times) {
    if (!std::isfinite(t)) throw Error("lanczos_resample: a time is not finite");
    const long lo = static_cast<long>(std::ceil((t - kLobes * scale) * in_rate));
    const long hi = static_cast<long>(std::floor((t + kLobes * scale) * in_rate));
    Eigen::VectorXd acc = Eigen::VectorXd::Zero(size);
    double total = 0;
    for (long i = lo; i <= hi; ++i) {
      const double x = (t - static_cast<double>(i) / in_rate) / scale;
      if (std::abs(x) >= kLobes) continue;
      const double w = sinc(x) * sinc(x / kLobes);
      acc += w * sample(i);
      total += w;
    }
    out.push_back(acc / total);
  }
  return out;
}

}  // namespace hood_cloth
