// Start-up parameters of cloth_node (private namespace, usually loaded from config/node/*.yaml),
// read and validated once. Run-time knobs live in ~tuning (dynamic_reconfigure, cfg/Cloth.cfg).
#pragma once

#include <xmlrpcpp/XmlRpcValue.h>

#include <map>
#include <string>

#include "hood_cloth/core/types.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {

/// Thrown for unusable node parameters; what() names the parameter and the reason.
class ParamError : public Error {
 public:
  using Error::Error;
};

/// Where the body comes from.
enum class BodyInput {
  kJointStates,  ///< sensor_msgs/JointState + the URDF, root pose world -> root from tf
  kBodyMesh,     ///< hood_cloth/BodyMesh (a skinned body from an upstream node)
  kTf,           ///< no body: input frames are the transforms of `trigger_frame` on /tf
};

/// "joint_states", "body_mesh" or "tf".
const char* to_string(BodyInput input);

struct NodeParams {
  std::string scene;   ///< scene YAML: path or package:// URI (required)
  std::string solver;  ///< "newton" or "network"; "" = the scene's solver.type
  /// Network model (.safetensors: path or package:// URI); "" = the scene's solver.weights.
  std::string weights;
  int threads = -1;  ///< network engine threads (0: one per hardware thread); -1 = the scene's
  bool body_input_auto = true;  ///< body.input: auto (from the scene's body type)
  BodyInput body_input = BodyInput::kJointStates;
  /// Parameter holding the URDF (robot_description); "" = the scene's body.urdf file.
  std::string urdf_param = "robot_description";
  std::string joint_states_topic;  ///< "" = the scene's body.joint_states_topic
  std::string body_mesh_topic = "body_mesh";
  std::string world_frame;    ///< "" = the scene's body.world_frame
  std::string root_frame;     ///< "" = the scene's body.root_frame, else the URDF root link
  std::string trigger_frame;  ///< tf input: "" = the scene's first frame
  double tf_timeout = 0.05;   ///< s to wait for a transform at a body frame's stamp
  /// Input subscriber queue; 1 (the latest frame only): a node slower than its input skips
  /// frames rather than answering ever older ones.
  int queue_size = 1;
  /// Fraction of dt: a grid time at most this much after an input stamp is stepped to with
  /// that input (absorbs stamp jitter when the input rate matches the scene's).
  double step_tolerance = 0.25;
  double max_gap = 0.5;   ///< s; a longer gap between body frames resets the garments
  int lead_in_steps = 0;  ///< steps from the rest configuration to the first body frame
  int max_failures = 3;   ///< consecutive failed steps before a reset
  /// Steps per body frame at most (0: no limit). A node slower than real time compresses the
  /// body's motion since its last step into this many steps (simulated time runs slow).
  int max_steps_per_frame = 10;
  std::string output_ns = "hood_cloth";  ///< outputs on <output_ns>/<garment>/{marker,mesh,points}
  bool publish_marker = true, publish_mesh = true, publish_points = true;
  double strain_color_max = 0.1;  ///< strain drawn red in the marker (0.1 = 10 %)
  bool lazy_subscribe = true;     ///< subscribe to the body input only while outputs have readers

  /// Reads the private namespace's parameters (a struct, as ros::param::get of the namespace
  /// returns it; `where` names it in errors). Unknown keys, wrong types and out-of-range values
  /// throw ParamError naming the key. `tuning` holds dynamic_reconfigure's start values: each
  /// key must be a knob of cfg/Cloth.cfg, of its type and within its range (they are checked,
  /// not read: the node reads them through dynamic_reconfigure); `diagnostic_period`
  /// (diagnostic_updater) is skipped.
  static NodeParams from_xmlrpc(const XmlRpc::XmlRpcValue& ns, const std::string& where);
};

/// The node's scene: params.scene resolved (package:// through `packages`, then
/// ROS_PACKAGE_PATH; a relative path against `base_dir`) and loaded, with the node's solver,
/// weights (resolved the same way) and threads applied over the scene's. `where` is the node's
/// private namespace, for errors. Throws ParamError naming `where`/scene when the scene does not
/// resolve, `where`/solver or weights for unusable overrides, `where`/time/max_gap when it does
/// not exceed the scene's dt; SceneError for an unusable scene file.
SceneConfig load_node_scene(const NodeParams& params, const std::string& base_dir,
                            const std::map<std::string, std::string>& packages,
                            const std::string& where);

/// The body input the node uses for `config`: params.body_input, or with body/input auto the
/// one that fits the scene's body.type (urdf: joint states; mesh_sequence: body meshes; none:
/// tf). Throws ParamError naming `where`/body/input when the input does not fit the body type.
BodyInput node_body_input(const NodeParams& params, const SceneConfig& config,
                          const std::string& where);

}  // namespace hood_cloth
