#include "hood_cloth/ros/scene_motion.h"

#include <fmt/format.h>

#include "hood_cloth/ros/bag_io.h"

namespace hood_cloth {

SceneMotion::SceneMotion(const SceneModel& model, const std::string& motion,
                         const std::string& frames_motion)
    : model_(model) {
  const SceneConfig& config = model.config;
  // The body motion: joint states (URDF) or the scene's mesh sequence timing.
  const std::string motion_path = motion.empty() ? config.body.motion : motion;
  motion_path_ = motion_path;
  if (model.body) {
    if (motion_path.empty())
      throw SceneError(fmt::format("{}: body.motion: no motion bag given", config.path));
    std::vector<std::string> joint_order;
    for (const auto& j : model.body->joints()) joint_order.push_back(j.name);
    motion_ = read_joint_motion_bag(
        motion_path, config.body.joint_states_topic, joint_order, config.body.world_frame,
        config.body.root_frame.empty() ? model.body->root_link() : config.body.root_frame,
        config.body.rest_root);
  }
  const std::string frames_path = frames_motion.empty() ? config.frames_motion : frames_motion;
  std::vector<std::string> external_names;
  for (const auto& f : config.frames) external_names.push_back(f.name);
  if (!frames_path.empty() && !external_names.empty()) {
    frames_motion_ = read_frame_motion_bag(frames_path, config.body.world_frame, external_names);
  }
  external_.resize(external_names.size());

  if (!model.body) {
    // No joint motion: the input frames are the mesh sequence's, else the frames bag's.
    motion_.name = model.body_sequence ? "mesh_sequence" : frames_motion_.name;
    const std::vector<double> times =
        model.body_sequence ? model.body_sequence->times : frames_motion_.times;
    if (times.empty()) {
      throw SceneError(
          fmt::format("{}: nothing drives the scene (no body motion, mesh sequence "
                      "or frames_motion)",
                      config.path));
    }
    // A mesh sequence has no stamps of its own: it starts with the frames bag (when there is
    // one), so that a bag recorded at any ROS time drives the frames from the sequence's start.
    motion_.start_stamp = frames_motion_.num_frames() > 0 ? frames_motion_.start_stamp : 0.0;
    for (double t : times) {
      motion_.times.push_back(t - times.front());
      motion_.positions.emplace_back();
      motion_.root_poses.push_back(Isometry::Identity());
    }
  }
}

void SceneMotion::body_at(double t, BodyFrame& out) {
  const SceneConfig& config = model_.config;
  for (size_t f = 0; f < external_.size(); ++f) {
    external_[f] = frames_motion_.num_frames() > 0
                       ? sample_frame(frames_motion_, static_cast<int>(f),
                                      t + motion_.start_stamp - frames_motion_.start_stamp)
                       : config.frames[f].rest_pose;
  }
  if (model_.body) {
    sample_motion(motion_, t, q_, root_);
    pose_body_frame(model_, q_, root_, external_, t, out);
  } else {
    pose_body_frame(model_, Eigen::VectorXd(), Isometry::Identity(), external_, t, out);
    if (model_.body_sequence) model_.body_sequence->sample(t, out.body);
  }
}

SceneCase parse_scene_case(const std::string& spec) {
  const size_t colon = spec.find(".yaml:");
  if (colon == std::string::npos) return {spec, ""};
  return {spec.substr(0, colon + 5), spec.substr(colon + 6)};
}

}  // namespace hood_cloth
