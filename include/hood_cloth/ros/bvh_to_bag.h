// The BVH-to-bag command: a motion capture clip retargeted onto a URDF body (the mannequin by
// default) and written as a body-motion bag: sensor_msgs/JointState on /joint_states and
// world -> <root link> on /tf, stamped from RetargetOptions::start_stamp (1 s). No roscore.
#pragma once

#include <string>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/mocap/retarget.h"

namespace hood_cloth {

struct BvhToBagOptions {
  /// Retargeting map: a path or a package:// URI (resolved through ROS_PACKAGE_PATH).
  std::string map = "package://hood_cloth/config/retarget/mannequin_cmu.yaml";
  /// Target URDF (path or package:// URI); empty: the default mannequin, as
  /// assets::make_mannequin() builds it (the model data/mannequin/mannequin.urdf is written from).
  std::string urdf;
  RetargetOptions retarget;  ///< rate, start, duration, lead-in, first stamp
  std::string joint_topic = "/joint_states";
  std::string world_frame = "world";
  bool progress = true;  ///< a progress line on stderr while retargeting (if it is a terminal)
};

/// What bvh_to_bag() made.
struct BvhToBagResult {
  JointMotion motion;  ///< as written to the bag
  RetargetStats stats;
  KinematicTree body;  ///< the target body (for joint names and limits)
  /// Per clearance rule of the map (none without rules): what keep_links_clear() changed.
  std::vector<ClearanceStats> clearance;
};

/// Reads `bvh_path`, retargets it, applies the map's clearance rules (with the target body's
/// meshes) and writes `bag_path` (folders created). Throws BvhError,
/// RetargetError, UrdfError, ResourceError or BagError naming the file and the reason.
BvhToBagResult bvh_to_bag(const std::string& bvh_path, const std::string& bag_path,
                          const BvhToBagOptions& options);

/// A few lines describing a run: frames and duration, root scale and floor lift, the sole
/// height range, the bones with the largest misfits, joints often at a limit, and joints faster
/// than their URDF velocity limit.
std::string describe_bvh_to_bag(const BvhToBagResult& result);

}  // namespace hood_cloth
