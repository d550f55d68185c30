// Inside of ClothNode, shared by cloth_node*.cpp (setup and stepping, outputs and diagnostics,
// services and dynamic_reconfigure).
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <hood_cloth/AttachPins.h>
#include <hood_cloth/BodyMesh.h>
#include <hood_cloth/ClothConfig.h>
#include <hood_cloth/DetachPins.h>
#include <hood_cloth/GarmentMesh.h>
#include <hood_cloth/Reset.h>
#include <hood_cloth/SetMaterial.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/Marker.h>

#include <boost/thread/recursive_mutex.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/ros/body_input.h"
#include "hood_cloth/ros/cloth_node.h"
#include "hood_cloth/ros/node_params.h"
#include "hood_cloth/ros/step_clock.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {

/// The last two body inputs (times relative to the clock's anchor), sampled between them with
/// the core's interpolation (sample_motion, sample_frame, BodyMeshSequence::sample: linear,
/// slerp for rotations, clamped at the ends).
class InputHistory {
 public:
  void clear();
  /// Appends an input at relative time `t` (s), dropping the older of two.
  void push(double t, const Eigen::VectorXd& q, const Isometry& root,
            const std::vector<Isometry>& external, const Points* mesh);
  /// Replaces the newest input's data (an input with a repeated stamp).
  void replace_last(const Eigen::VectorXd& q, const Isometry& root,
                    const std::vector<Isometry>& external, const Points* mesh);
  /// The inputs at relative time t (s); outputs are resized only when their size differs.
  void sample(double t, Eigen::VectorXd& q, Isometry& root, std::vector<Isometry>& external,
              Points* mesh) const;
  /// Moves the older of two inputs to relative time t (s): a retimed plan compresses the
  /// motion between them into its steps.
  void retime_older(double t);
  /// Adds a track for a new external frame held at `pose` in every stored input.
  void add_frame(const Isometry& pose);
  bool empty() const { return joints_.times.empty(); }

 private:
  JointMotion joints_;       // positions may be empty (bodies without joints)
  FrameMotion frames_;       // one track per external frame
  BodyMeshSequence meshes_;  // frames only for body-mesh input
};

/// Per-garment publishers and reused buffers.
struct GarmentOutput {
  ros::Publisher marker, mesh, points;
  Points x, v, normals;
  Eigen::VectorXd strain;
};

/// Counters over the current diagnostics window (reset at each diagnostics update).
struct NodeStats {
  long inputs = 0, steps = 0, dropped = 0, failures = 0, resets = 0, published = 0;
  double step_seconds = 0;      // wall time spent stepping
  double sim_seconds = 0;       // simulated time advanced
  double max_step_seconds = 0;  // wall time of the slowest step
  std::string last_problem;     // the last input or step problem, for the summary
};

struct ClothNode::Impl {
  Impl(ros::NodeHandle nh, ros::NodeHandle pnh, const std::string& name);
  /// Stops every source of callbacks (input, timer, services, reconfigure, tf, publishers'
  /// reader callbacks) before the members they use are destroyed.
  ~Impl();

  // --- setup (cloth_node.cpp)
  void load_body_and_model();
  void setup_outputs();
  void update_subscription();  // call with mutex held
  int count_readers() const;

  // --- inputs and stepping (cloth_node.cpp)
  void on_joint_state(const sensor_msgs::JointState::ConstPtr& msg);
  void on_body_mesh(const BodyMesh::ConstPtr& msg);
  void on_tf(const tf2_msgs::TFMessage::ConstPtr& msg);
  /// Before the lookups of an input: a stamp before the previous input's (a looping bag
  /// without --clock) clears the tf buffer once, whose newer transforms would shadow the new ones.
  void begin_input(const ros::Time& stamp);
  /// World pose of `frame` at `stamp`, waiting up to tf_timeout (wall clock) when `wait`.
  bool lookup(const std::string& frame, const ros::Time& stamp, bool wait, Isometry& pose,
              std::string& error) const;
  /// Poses of the external frames at `stamp` into in_ext; false (problem logged) when a frame
  /// that a pin set follows has no transform; other frames keep their last pose.
  bool lookup_external(const ros::Time& stamp);
  /// Runs the clock's plan for one usable input and publishes the answer.
  void process_input(const ros::Time& stamp);
  void restart_simulation();
  void rebuild_simulator();
  /// Logs a problem of a kind ("tf", "joint_states", "step", ...), throttled per kind.
  void note_problem(const std::string& kind, const std::string& problem);
  void update_required_frames();

  // --- outputs and diagnostics (cloth_node_outputs.cpp)
  void publish(const ros::Time& stamp, double offset);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  /// "newton", or "network (<weights>, <n> engine thread(s))".
  std::string solver_description() const;

  // --- services and dynamic_reconfigure (cloth_node_services.cpp)
  void setup_services();
  bool on_reset(Reset::Request& req, Reset::Response& res);
  bool on_attach(AttachPins::Request& req, AttachPins::Response& res);
  bool on_detach(DetachPins::Request& req, DetachPins::Response& res);
  bool on_set_material(SetMaterial::Request& req, SetMaterial::Response& res);
  void on_reconfigure(ClothConfig& config, uint32_t level);

  ros::NodeHandle nh, pnh;
  std::string name;
  NodeParams params;
  BodyInput input = BodyInput::kJointStates;
  std::string input_topic, input_description;
  std::string world_frame, root_frame, trigger_frame;

  SceneModel model;
  std::unique_ptr<Simulator> sim;
  SceneState state, good;  // good: before the steps of the current input
  std::optional<StepClock> clock;
  int consecutive_failures = 0;
  double busy = 0;  // ROS-time s spent on the previous input (the caller's lag, for gaps)

  std::unique_ptr<JointStateMerger> joints;
  Triangles mesh_faces;  // body-mesh input topology
  Points mesh_in;        // the latest body mesh (world)
  // The newest input: joint positions, root pose, external frame poses (mesh: mesh_in).
  Eigen::VectorXd in_q;
  Isometry in_root = Isometry::Identity();
  std::vector<Isometry> in_ext;
  InputHistory history;
  bool tf_cleared_for_jump = false;
  std::vector<char> required_frame;  // per external frame: a pin set follows it
  // Scratch reused between steps.
  Eigen::VectorXd q;
  Isometry root = Isometry::Identity();
  std::vector<Isometry> ext;
  Points mesh_at;
  BodyFrame next;

  tf2_ros::Buffer tf_buffer;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener;

  ros::Subscriber input_sub;
  std::vector<GarmentOutput> outputs;
  ros::ServiceServer reset_srv, attach_srv, detach_srv, material_srv;
  boost::recursive_mutex reconfigure_mutex;
  std::unique_ptr<dynamic_reconfigure::Server<ClothConfig>> reconfigure;
  ClothConfig tuning;  // as last applied
  diagnostic_updater::Updater updater;
  ros::Timer diagnostics_timer;
  NodeStats stats;
  ros::WallTime stats_since = ros::WallTime::now();
  struct ProblemLog {
    ros::WallTime last;
    long suppressed = 0;
  };
  std::map<std::string, ProblemLog> problem_log;
  bool sleeping = false;
  bool shutting_down = false;  // set by ~Impl: reader changes no longer (re)subscribe the input

  mutable std::mutex mutex;
};

}  // namespace hood_cloth
