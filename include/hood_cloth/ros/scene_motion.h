// What drives a scene offline: its body-motion bag (URDF bodies), the /tf bag of its external
// frames, or its mesh sequence's timing, sampled into BodyFrames at any time. Shared by hood_sim
// (offline_sim) and hood_peers.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {

class SceneMotion {
 public:
  /// Reads the scene's inputs: `motion` ("" = the scene's body.motion) for a URDF body, and
  /// `frames_motion` ("" = the scene's frames_motion) for its external frames. Keeps a
  /// reference to `model`. Throws SceneError when a URDF body has no motion bag or nothing drives
  /// the scene, BagError on an unusable bag.
  SceneMotion(const SceneModel& model, const std::string& motion = "",
              const std::string& frames_motion = "");
  /// The input frames: times (s from the first input frame), start stamp, name. Without a URDF
  /// body, the mesh sequence's or the frames bag's times (identity root poses, no joints); a mesh
  /// sequence's start stamp is the frames bag's (its frame 0 plays with the bag's first pose),
  /// 0 without a bag.
  const JointMotion& motion() const { return motion_; }
  /// The motion bag: the `motion` given, else the scene's body.motion (read for URDF bodies only).
  const std::string& motion_path() const { return motion_path_; }
  /// The body and frames at motion time t (s from the first input frame), written into `out`
  /// (out.time = t).
  void body_at(double t, BodyFrame& out);

 private:
  const SceneModel& model_;
  JointMotion motion_;
  std::string motion_path_;
  FrameMotion frames_motion_;
  std::vector<Isometry> external_;
  Eigen::VectorXd q_;
  Isometry root_ = Isometry::Identity();
};

/// A case of the measuring tools' command lines: "SCENE.yaml" (the scene with its own motion) or
/// "SCENE.yaml:MOTION.bag" (another motion bag).
struct SceneCase {
  std::string scene;
  std::string motion;  ///< "" = the scene's own
};
SceneCase parse_scene_case(const std::string& spec);

}  // namespace hood_cloth
