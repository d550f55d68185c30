// cloth_node: live garment simulation in ROS 1. One class serves both the node (src/nodes/
// cloth_node.cpp) and the nodelet (hood_cloth/ClothNodelet). It adds no physics of its own: the
// scene, the step and the solver are the core's (SceneModel, Simulator).
//
// Inputs (body.input, default from the scene's body type):
//   joint_states  sensor_msgs/JointState + the URDF from `robot_description` (or the scene's
//                 file); root pose world -> root link from tf at each message's stamp
//   body_mesh     hood_cloth/BodyMesh (skinned body; positions in header.frame_id)
//   tf            no body; each transform of the trigger frame on /tf is a body frame
// Pinned sets follow body links (forward kinematics) or tf frames (looked up at the body
// frame's stamp). Steps are taken at the scene's dt on a fixed grid (StepClock); every input
// frame is answered with the garment state at its own stamp.
//
// Outputs per garment, on <output.namespace>/<garment>/:
//   marker  visualization_msgs/Marker TRIANGLE_LIST, per-vertex colour by strain
//   mesh    hood_cloth/GarmentMesh (positions, normals, velocities, triangles)
//   points  sensor_msgs/PointCloud2 (x, y, z, normal_x, normal_y, normal_z; float32)
// A topic nobody reads is not filled; with output.lazy_subscribe the body input is subscribed
// only while some output has a reader. Diagnostics on /diagnostics (diagnostic_updater).
//
// Services (private): reset (hood_cloth/Reset), attach_pins (AttachPins), detach_pins
// (DetachPins), set_material (SetMaterial). Run-time knobs: dynamic_reconfigure in ~tuning.
#pragma once

#include <ros/node_handle.h>

#include <memory>
#include <string>

namespace hood_cloth {

class ClothNode {
 public:
  /// Reads and validates the parameters in `private_nh` (see NodeParams), loads the scene and
  /// the body, and starts publishers, services, dynamic_reconfigure and diagnostics. Topics and
  /// robot_description resolve in `nh`. `name` is the node's or nodelet's name (for
  /// diagnostics). Throws hood_cloth::Error (ParamError, SceneError, UrdfError, ...) naming the
  /// parameter or file and the reason.
  ClothNode(ros::NodeHandle nh, ros::NodeHandle private_nh, const std::string& name);
  ~ClothNode();
  ClothNode(const ClothNode&) = delete;
  ClothNode& operator=(const ClothNode&) = delete;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace hood_cloth
