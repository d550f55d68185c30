#include "hood_cloth/ros/bvh_to_bag.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <unistd.h>

#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/body/resource.h"
#include "hood_cloth/mocap/bvh.h"
#include "hood_cloth/ros/bag_io.h"

namespace hood_cloth {
namespace {

constexpr double kDegree = 180.0 / 3.14159265358979323846;

KinematicTree target_body(const std::string& urdf) {
  if (urdf.empty()) {
    const assets::Mannequin m = assets::make_mannequin();
    return KinematicTree::from_urdf_string(
        assets::mannequin_urdf(m, assets::mannequin_link_meshes(m)), "the default mannequin");
  }
  return KinematicTree::from_urdf_file(ResourceResolver("").resolve(urdf));
}

// The target body with its link meshes, for the map's clearance rules. The built-in mannequin's
// meshes are the bundled data/mannequin/ files (written from the same code).
BodyModel target_meshes(const std::string& urdf) {
  const std::string path =
      urdf.empty() ? "package://hood_cloth/data/mannequin/mannequin.urdf" : urdf;
  return BodyModel::from_urdf_file(ResourceResolver("").resolve(path));
}

}  // namespace

BvhToBagResult bvh_to_bag(const std::string& bvh_path, const std::string& bag_path,
                          const BvhToBagOptions& options) {
  const BvhClip clip = read_bvh(bvh_path);
  const RetargetMap map = RetargetMap::from_yaml_file(ResourceResolver("").resolve(options.map));
  BvhToBagResult result{JointMotion{}, RetargetStats{}, target_body(options.urdf), {}};
  const Retargeter retargeter(clip, result.body, map);
  RetargetProgress progress;
  // A progress line where someone watches (not in logs).
  if (options.progress && isatty(fileno(stderr))) {
    progress = [&](int done, int total) {
      if (done % 50 != 0 && done != total) return;
      std::fprintf(stderr, "\rretargeting %s: %d/%d capture frames", clip.source.c_str(), done,
                   total);
      if (done == total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    };
  }
  result.motion = retargeter.retarget(clip, options.retarget, &result.stats, progress);
  if (!map.clearance.rules.empty()) {
    result.clearance = keep_links_clear(target_meshes(options.urdf), map.clearance, result.motion);
  }
  write_joint_motion_bag(bag_path, result.motion, options.joint_topic, options.world_frame,
                         result.body.links().front().name);
  return result;
}

std::string describe_bvh_to_bag(const BvhToBagResult& r) {
  const RetargetStats& s = r.stats;
  const JointMotion& m = r.motion;
  std::string out = fmt::format(
      "{} frames at {} Hz ({:.2f} s, the first {} a lead-in from the rest pose) from {} capture "
      "frames\n",
      m.num_frames(), m.rate_hz, m.times.back(), s.lead_in_frames, s.capture_frames);
  out += fmt::format(
      "root scale {:.4f}, floor lift {:+.4f} m, lowest sole point {:+.3f} .. {:+.3f} m\n",
      s.root_scale, s.floor_lift, s.sole_min, s.sole_max);
  std::vector<size_t> order(s.bone_links.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return s.bone_mean_misfit[a] > s.bone_mean_misfit[b]; });
  out += "largest misfits (mean / max, degrees; direction only in brackets):";
  for (size_t k = 0; k < std::min<size_t>(4, order.size()); ++k) {
    const size_t b = order[k];
    out += fmt::format(" {} {:.1f}/{:.1f} ({:.1f}/{:.1f})", s.bone_links[b],
                       s.bone_mean_misfit[b] * kDegree, s.bone_max_misfit[b] * kDegree,
                       s.bone_mean_direction_misfit[b] * kDegree,
                       s.bone_max_direction_misfit[b] * kDegree);
  }
  out += "\n";
  for (const ClearanceStats& c : r.clearance) {
    out += fmt::format(
        "clearance {}: {} frames turned, by up to {:.1f} degrees; least clearance {:+.1f} mm "
        "-> {:+.1f} mm\n",
        c.joint, c.frames_corrected, c.max_correction * kDegree, 1e3 * c.min_clearance_before,
        1e3 * c.min_clearance_after);
  }
  std::string limits, fast;
  for (size_t j = 0; j < r.body.joints().size(); ++j) {
    const BodyJoint& joint = r.body.joints()[j];
    if (s.at_limit_fraction[j] >= 0.05) {
      limits += fmt::format(" {} {:.0f}%", joint.name, 100 * s.at_limit_fraction[j]);
    }
    if (joint.velocity_limit > 0 && s.max_speed[j] > joint.velocity_limit) {
      fast += fmt::format(" {} {:.1f} at {:.2f} s (limit {:.1f})", joint.name, s.max_speed[j],
                          s.max_speed_time[j], joint.velocity_limit);
    }
  }
  if (!limits.empty()) out += "at a limit in >= 5% of the frames:" + limits + "\n";
  if (!fast.empty()) out += "faster than the URDF velocity limit (rad/s):" + fast + "\n";
  if (!s.unmapped_joints.empty()) {
    out += "not driven (held at 0):";
    for (const auto& j : s.unmapped_joints) out += " " + j;
    out += "\n";
  }
  return out;
}

}  // namespace hood_cloth
