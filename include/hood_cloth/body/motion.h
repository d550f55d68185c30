// Time series that drive a scene: joint trajectories of a body and poses of named frames.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// A body motion: joint positions and the root link's world pose at increasing times.
/// This is what a body-motion bag (sensor_msgs/JointState + /tf) holds, in core form.
struct JointMotion {
  std::string name;
  bool held_out = false;                   ///< part of the evaluation set, never trained on
  double rate_hz = 30.0;                   ///< nominal rate of `times`
  double start_stamp = 0.0;                ///< absolute time (s, e.g. ROS time) of times == 0
  std::vector<std::string> joint_names;    ///< names of the columns of each positions entry
  std::vector<double> times;               ///< s from the motion's start, strictly increasing
  std::vector<Eigen::VectorXd> positions;  ///< one per time, rad or m, in joint_names order
  std::vector<Isometry> root_poses;        ///< one per time: world -> root link

  int num_frames() const { return static_cast<int>(times.size()); }
  /// Throws Error naming the motion on size mismatches, non-increasing times or non-finite values.
  void validate() const;
};

/// World poses of named frames (e.g. the grippers holding a towel) at increasing times.
struct FrameMotion {
  std::string name;
  double rate_hz = 30.0;
  double start_stamp = 0.0;  ///< absolute time (s) of times == 0
  std::vector<std::string> frame_names;
  std::vector<double> times;                 ///< s, strictly increasing
  std::vector<std::vector<Isometry>> poses;  ///< poses[frame_index][time_index]: world -> frame

  int num_frames() const { return static_cast<int>(times.size()); }
  /// Throws Error naming the motion on size mismatches, non-increasing times or non-finite values.
  void validate() const;
};

/// Linear interpolation of joint positions and root pose (slerp) at time t, clamped to the ends.
void sample_motion(const JointMotion& motion, double t, Eigen::VectorXd& positions, Isometry& root);
/// Pose of frame `frame_index` at time t (lerp + slerp), clamped to the ends.
Isometry sample_frame(const FrameMotion& motion, int frame_index, double t);

}  // namespace hood_cloth
