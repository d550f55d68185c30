// ClothNode: parameters, scene and body loading, body inputs, stepping on the clock's grid.
#include <fmt/format.h>
#include <ros/package.h>
#include <tf2/exceptions.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "cloth_node_impl.h"
#include "hood_cloth/body/resource.h"
#include "hood_cloth/ros/scene_edit.h"

namespace hood_cloth {
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// InputHistory

void InputHistory::clear() {
  joints_.times.clear();
  joints_.positions.clear();
  joints_.root_poses.clear();
  frames_.times.clear();
  frames_.poses.clear();
  meshes_.times.clear();
  meshes_.frames.clear();
}

void InputHistory::push(double t, const Eigen::VectorXd& q, const Isometry& root,
                        const std::vector<Isometry>& external, const Points* mesh) {
  if (joints_.times.empty()) frames_.poses.assign(external.size(), {});
  if (joints_.times.size() == 2) {
    // Keep two inputs: the newer one moves to the front, its storage is reused for the new one.
    joints_.times[0] = joints_.times[1];
    joints_.positions[0].swap(joints_.positions[1]);
    joints_.root_poses[0] = joints_.root_poses[1];
    frames_.times[0] = frames_.times[1];
    for (auto& track : frames_.poses) track[0] = track[1];
    if (mesh) {
      meshes_.times[0] = meshes_.times[1];
      meshes_.frames[0].swap(meshes_.frames[1]);
    }
    joints_.times[1] = frames_.times[1] = t;
    joints_.positions[1] = q;
    joints_.root_poses[1] = root;
    for (size_t f = 0; f < frames_.poses.size(); ++f) frames_.poses[f][1] = external[f];
    if (mesh) {
      meshes_.times[1] = t;
      meshes_.frames[1] = *mesh;
    }
    return;
  }
  joints_.times.push_back(t);
  joints_.positions.push_back(q);
  joints_.root_poses.push_back(root);
  frames_.times.push_back(t);
  for (size_t f = 0; f < frames_.poses.size(); ++f) frames_.poses[f].push_back(external[f]);
  if (mesh) {
    meshes_.times.push_back(t);
    meshes_.frames.push_back(*mesh);
  }
}

void InputHistory::replace_last(const Eigen::VectorXd& q, const Isometry& root,
                                const std::vector<Isometry>& external, const Points* mesh) {
  if (joints_.times.empty()) return;
  joints_.positions.back() = q;
  joints_.root_poses.back() = root;
  for (size_t f = 0; f < frames_.poses.size(); ++f) frames_.poses[f].back() = external[f];
  if (mesh && !meshes_.frames.empty()) meshes_.frames.back() = *mesh;
}

void InputHistory::sample(double t, Eigen::VectorXd& q, Isometry& root,
                          std::vector<Isometry>& external, Points* mesh) const {
  sample_motion(joints_, t, q, root);
  external.resize(frames_.poses.size());
  for (size_t f = 0; f < frames_.poses.size(); ++f) {
    external[f] = sample_frame(frames_, static_cast<int>(f), t);
  }
  if (mesh && !meshes_.frames.empty()) meshes_.sample(t, *mesh);
}

void InputHistory::retime_older(double t) {
  if (joints_.times.size() != 2) return;
  joints_.times[0] = frames_.times[0] = t;
  if (!meshes_.times.empty()) meshes_.times[0] = t;
}

void InputHistory::add_frame(const Isometry& pose) {
  frames_.poses.emplace_back(frames_.times.size(), pose);
}

// ---------------------------------------------------------------------------------------------
// Setup

ClothNode::ClothNode(ros::NodeHandle nh, ros::NodeHandle private_nh, const std::string& name)
    : impl_(std::make_unique<Impl>(nh, private_nh, name)) {}

ClothNode::~ClothNode() = default;

ClothNode::Impl::~Impl() {
  // Members are destroyed in reverse order of declaration: the mutex and the outputs before the
  // input subscription, so a callback still running on a spinner thread would publish on
  // destroyed publishers (seen under ASan: "isLatched() on an invalid Publisher" when a test
  // destroyed the node right after receiving its mesh, inside the callback's publish()). Taking
  // the mutex waits for the callback in flight; each shutdown below waits for its own callbacks
  // (roscpp's callback queue) and queues no new ones.
  {
    std::lock_guard<std::mutex> lock(mutex);
    shutting_down = true;
  }
  input_sub.shutdown();
  diagnostics_timer.stop();
  for (ros::ServiceServer* s : {&reset_srv, &attach_srv, &detach_srv, &material_srv}) s->shutdown();
  reconfigure.reset();
  tf_listener.reset();
  for (GarmentOutput& o : outputs) {
    o.marker.shutdown();
    o.mesh.shutdown();
    o.points.shutdown();
  }
}

ClothNode::Impl::Impl(ros::NodeHandle nh_in, ros::NodeHandle pnh_in, const std::string& name_in)
    : nh(nh_in), pnh(pnh_in), name(name_in), updater(nh_in, pnh_in, name_in) {
  XmlRpc::XmlRpcValue ns;
  ros::param::get(pnh.getNamespace(), ns);
  params = NodeParams::from_xmlrpc(ns, pnh.getNamespace());
  load_body_and_model();
  update_required_frames();

  sim = std::make_unique<Simulator>(model);
  sim->reset(state);
  good = state;
  StepClock::Options clock_options;
  clock_options.dt = model.config.dt;
  clock_options.tolerance = params.step_tolerance;
  clock_options.max_gap = params.max_gap;
  clock_options.lead_in_steps = params.lead_in_steps;
  clock_options.max_steps = params.max_steps_per_frame;
  clock.emplace(clock_options);
  in_root = model.config.body.rest_root;
  in_q = Eigen::VectorXd::Zero(model.body ? static_cast<Eigen::Index>(model.body->joints().size())
                                          : 0);
  for (const auto& f : model.config.frames) in_ext.push_back(f.rest_pose);

  tf_listener = std::make_unique<tf2_ros::TransformListener>(tf_buffer, nh);
  {
    // Reader callbacks may run at once on a nodelet manager's threads.
    std::lock_guard<std::mutex> lock(mutex);
    setup_outputs();
  }
  setup_services();
  updater.setHardwareID(fmt::format("hood_cloth scene '{}'", model.config.name));
  updater.add("cloth simulation",
              [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(s); });
  diagnostics_timer =
      nh.createTimer(ros::Duration(0.1), [this](const ros::TimerEvent&) { updater.update(); });

  std::string garments;
  for (const auto& g : model.garments) {
    garments += fmt::format("{}{} ({} vertices)", garments.empty() ? "" : ", ", g.name,
                            g.cloth.num_vertices());
  }
  ROS_INFO(
      "%s: scene '%s' (%s), body input %s, world frame '%s', dt %.1f ms, solver %s; "
      "outputs on %s/<garment>/{marker,mesh,points}",
      name.c_str(), model.config.name.c_str(), garments.c_str(), input_description.c_str(),
      world_frame.c_str(), 1e3 * model.config.dt, solver_description().c_str(),
      nh.resolveName(params.output_ns).c_str());
  std::lock_guard<std::mutex> lock(mutex);
  update_subscription();
}

void ClothNode::Impl::load_body_and_model() {
  const std::string where = pnh.getNamespace();
  std::map<std::string, std::string> packages;
  if (const std::string own = ros::package::getPath("hood_cloth"); !own.empty()) {
    packages["hood_cloth"] = own;
  }
  SceneConfig config = load_node_scene(params, fs::current_path().string(), packages, where);
  input = node_body_input(params, config, where);

  world_frame = params.world_frame.empty() ? config.body.world_frame : params.world_frame;
  if (input == BodyInput::kJointStates) {
    if (params.urdf_param.empty()) {
      model = SceneModel::build(config);
      input_description = fmt::format("joint_states (URDF {})", config.body.urdf);
    } else {
      std::string xml;
      const std::string key = nh.resolveName(params.urdf_param);
      if (!nh.getParam(params.urdf_param, xml)) {
        throw ParamError(fmt::format(
            "{}/body/urdf_param: parameter '{}' is not set; load the URDF there (as for "
            "robot_state_publisher) or set body/urdf_param to '' to use the scene's file {}",
            where, key, config.body.urdf));
      }
      BodyLoadOptions options;
      options.prefer_collision = config.body.prefer_collision;
      if (!config.package_root.empty()) options.package_paths["hood_cloth"] = config.package_root;
      // Relative mesh paths in robot_description: the scene's URDF folder is the best guess.
      const std::string base_dir = fs::path(config.body.urdf).parent_path().string();
      model = build_scene_model(config, BodyModel::from_urdf_string(xml, base_dir, key, options));
      input_description = fmt::format("joint_states (URDF from {})", key);
    }
    joints = std::make_unique<JointStateMerger>(*model.body);
    root_frame = !params.root_frame.empty()        ? params.root_frame
                 : !config.body.root_frame.empty() ? config.body.root_frame
                                                   : model.body->root_link();
    input_topic = params.joint_states_topic.empty() ? config.body.joint_states_topic
                                                    : params.joint_states_topic;
    input_description += fmt::format(" on {}, root {} -> {} from tf", nh.resolveName(input_topic),
                                     world_frame, root_frame);
  } else {
    model = SceneModel::build(config);
    if (input == BodyInput::kBodyMesh) {
      input_topic = params.body_mesh_topic;
      mesh_faces = model.body_faces;
      input_description = fmt::format(
          "body_mesh on {} ({})", nh.resolveName(input_topic),
          mesh_faces.rows() > 0 ? fmt::format("{} vertices, from the scene", model.body_rest.rows())
                                : std::string("topology from the first message"));
    } else {
      trigger_frame = !params.trigger_frame.empty() ? params.trigger_frame
                      : !config.frames.empty()      ? config.frames.front().name
                                                    : std::string();
      if (trigger_frame.empty()) {
        throw ParamError(
            fmt::format("{}/body/trigger_frame: tf input needs a frame whose "
                        "transforms are the body frames, and the scene {} has no "
                        "frames",
                        where, config.path));
      }
      input_topic = "/tf";
      input_description = fmt::format("tf (a body frame per transform of '{}')", trigger_frame);
    }
  }
  for (const auto* frame : {&world_frame, &root_frame, &trigger_frame}) {
    if (!frame->empty() && frame->front() == '/') {
      throw ParamError(
          fmt::format("{}: frame '{}' starts with '/', which tf2 does not accept", where, *frame));
    }
  }
}

void ClothNode::Impl::update_required_frames() {
  required_frame.assign(model.config.frames.size(), 0);
  for (const auto& g : model.garments) {
    for (const auto& p : g.pins) {
      const int f = p.frame - model.num_body_links;
      if (f >= 0) required_frame[static_cast<size_t>(f)] = 1;
    }
  }
}

int ClothNode::Impl::count_readers() const {
  int readers = 0;
  for (const auto& o : outputs) {
    readers += static_cast<int>(o.marker.getNumSubscribers() + o.mesh.getNumSubscribers() +
                                o.points.getNumSubscribers());
  }
  return readers;
}

void ClothNode::Impl::update_subscription() {
  if (shutting_down) return;
  const bool want = !params.lazy_subscribe || count_readers() > 0;
  if (want && !input_sub) {
    const auto hints = ros::TransportHints().tcpNoDelay();
    switch (input) {
      case BodyInput::kJointStates:
        input_sub = nh.subscribe(input_topic, static_cast<uint32_t>(params.queue_size),
                                 &Impl::on_joint_state, this, hints);
        break;
      case BodyInput::kBodyMesh:
        input_sub = nh.subscribe(input_topic, static_cast<uint32_t>(params.queue_size),
                                 &Impl::on_body_mesh, this, hints);
        break;
      case BodyInput::kTf:
        // /tf carries every publisher's transforms: a deeper queue than the body inputs'.
        input_sub =
            nh.subscribe(input_topic, static_cast<uint32_t>(std::max(params.queue_size, 100)),
                         &Impl::on_tf, this, hints);
        break;
    }
    if (sleeping)
      ROS_INFO("%s: outputs have readers: subscribed to %s", name.c_str(),
               input_sub.getTopic().c_str());
    sleeping = false;
  } else if (!want) {
    if (input_sub) {
      ROS_INFO("%s: no output has readers: unsubscribed from %s (sleeping)", name.c_str(),
               input_sub.getTopic().c_str());
      input_sub.shutdown();
    }
    sleeping = true;
  }
}

// ---------------------------------------------------------------------------------------------
// Inputs

void ClothNode::Impl::note_problem(const std::string& kind, const std::string& problem) {
  stats.last_problem = problem;
  auto& t = problem_log[kind];
  const ros::WallTime now = ros::WallTime::now();
  if (t.last.isZero() || (now - t.last).toSec() >= 2.0) {
    if (t.suppressed > 0) {
      ROS_WARN("%s: %s (and %ld more %s problems in the last %.1f s)", name.c_str(),
               problem.c_str(), t.suppressed, kind.c_str(), (now - t.last).toSec());
    } else {
      ROS_WARN("%s: %s", name.c_str(), problem.c_str());
    }
    t.last = now;
    t.suppressed = 0;
  } else {
    ++t.suppressed;
  }
}

void ClothNode::Impl::begin_input(const ros::Time& stamp) {
  // tf2 drops transforms more than its cache length older than its newest one: after a jump
  // back that far (a looping bag without --clock), the new transforms are refused until the
  // buffer is cleared. Shorter jumps need nothing: the new transforms sit beside the old ones.
  const double back = clock->started() ? clock->last_stamp() - stamp.toSec() : 0.0;
  if (back > tf_buffer.getCacheLength().toSec() && !tf_cleared_for_jump) {
    tf_buffer.clear();
    tf_cleared_for_jump = true;
  }
}

bool ClothNode::Impl::lookup(const std::string& frame, const ros::Time& stamp, bool wait,
                             Isometry& pose, std::string& error) const {
  if (frame == world_frame) {
    pose = Isometry::Identity();
    return true;
  }
  // Wall-clock deadline: with simulated time stopped (a paused bag) a ROS-time wait never ends.
  const ros::WallTime deadline =
      ros::WallTime::now() + ros::WallDuration(wait ? params.tf_timeout : 0.0);
  while (true) {
    error.clear();
    if (tf_buffer.canTransform(world_frame, frame, stamp, &error)) {
      try {
        pose = tf2::transformToEigen(tf_buffer.lookupTransform(world_frame, frame, stamp));
        return true;
      } catch (const tf2::TransformException& e) {
        error = e.what();
      }
    }
    if (ros::WallTime::now() >= deadline || !ros::ok()) return false;
    ros::WallDuration(0.002).sleep();
  }
}

bool ClothNode::Impl::lookup_external(const ros::Time& stamp) {
  const auto& frames = model.config.frames;
  in_ext.resize(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    Isometry pose;
    std::string error;
    // A frame no pin set follows is not waited for; it keeps its last pose when missing.
    if (lookup(frames[f].name, stamp, required_frame[f] != 0, pose, error)) {
      in_ext[f] = pose;
    } else if (required_frame[f]) {
      note_problem("tf", fmt::format("no transform {} -> {} at {:.3f} s, body frame skipped: {}",
                                     world_frame, frames[f].name, stamp.toSec(), error));
      return false;
    }
  }
  return true;
}

void ClothNode::Impl::on_joint_state(const sensor_msgs::JointState::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex);
  ++stats.inputs;
  const InputCheck check = joints->merge(*msg);
  if (!check.problem.empty()) {
    note_problem("joint_states",
                 fmt::format("JointState on {}: {}", input_sub.getTopic(), check.problem));
  }
  if (!check.usable) {
    ++stats.dropped;
    return;
  }
  ros::Time stamp = msg->header.stamp;
  if (stamp.isZero()) {
    note_problem("joint_states", "JointState without a stamp: using the current time");
    stamp = ros::Time::now();
  }
  begin_input(stamp);
  std::string error;
  if (!lookup(root_frame, stamp, true, in_root, error)) {
    note_problem("tf", fmt::format("no transform {} -> {} (root) at {:.3f} s, body frame "
                                   "skipped: {}",
                                   world_frame, root_frame, stamp.toSec(), error));
    ++stats.dropped;
    return;
  }
  if (!lookup_external(stamp)) {
    ++stats.dropped;
    return;
  }
  in_q = joints->positions();
  process_input(stamp);
}

void ClothNode::Impl::on_body_mesh(const BodyMesh::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex);
  ++stats.inputs;
  const int expected = mesh_faces.rows() > 0 ? static_cast<int>(model.body_rest.rows()) : 0;
  const InputCheck check = read_body_mesh(*msg, expected, mesh_in, mesh_faces);
  if (!check.usable) {
    note_problem("body_mesh",
                 fmt::format("BodyMesh on {} at {:.3f} s dropped: {}", input_sub.getTopic(),
                             msg->header.stamp.toSec(), check.problem));
    ++stats.dropped;
    return;
  }
  ros::Time stamp = msg->header.stamp;
  if (stamp.isZero()) {
    note_problem("body_mesh", "BodyMesh without a stamp: using the current time");
    stamp = ros::Time::now();
  }
  begin_input(stamp);
  const std::string& frame = msg->header.frame_id;
  if (!frame.empty() && frame != world_frame) {
    Isometry pose;
    std::string error;
    if (!lookup(frame, stamp, true, pose, error)) {
      note_problem("tf", fmt::format("no transform {} -> {} (body mesh) at {:.3f} s, body frame "
                                     "skipped: {}",
                                     world_frame, frame, stamp.toSec(), error));
      ++stats.dropped;
      return;
    }
    for (Eigen::Index i = 0; i < mesh_in.rows(); ++i) {
      mesh_in.row(i) = (pose * Vec3(mesh_in.row(i).transpose())).transpose();
    }
  }
  if (!lookup_external(stamp)) {
    ++stats.dropped;
    return;
  }
  if (model.body_faces.rows() == 0) {
    // A body-less scene takes the stream's first mesh as the body at rest.
    set_body_mesh(model, mesh_faces, mesh_in);
    rebuild_simulator();
    sim->reset(state);
    ROS_INFO(
        "%s: body mesh from %s: %ld vertices, %ld triangles (its first frame is the rest "
        "configuration)",
        name.c_str(), input_sub.getTopic().c_str(), static_cast<long>(mesh_in.rows()),
        static_cast<long>(mesh_faces.rows()));
  }
  process_input(stamp);
}

void ClothNode::Impl::on_tf(const tf2_msgs::TFMessage::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex);
  for (const auto& t : msg->transforms) {
    const std::string& child = t.child_frame_id;
    if (child != trigger_frame &&
        !(child.size() == trigger_frame.size() + 1 && child.front() == '/' &&
          child.compare(1, child.npos, trigger_frame) == 0)) {
      continue;
    }
    ++stats.inputs;
    begin_input(t.header.stamp);
    if (!lookup_external(t.header.stamp)) {
      ++stats.dropped;
      continue;
    }
    process_input(t.header.stamp);
  }
}

// ---------------------------------------------------------------------------------------------
// Stepping

void ClothNode::Impl::rebuild_simulator() {
  // The simulator holds references into the model and caches (BVHs, Hessian patterns) of it.
  sim.reset();
  sim = std::make_unique<Simulator>(model);
}

void ClothNode::Impl::restart_simulation() {
  sim->reset(state);
  rebuild_simulator();
  history.clear();
  consecutive_failures = 0;
}

void ClothNode::Impl::process_input(const ros::Time& stamp) {
  const double t_abs = stamp.toSec();
  const double dt = model.config.dt;
  const StepClock::Plan plan = clock->plan(t_abs, busy);
  struct Busy {  // measures this input's work, however it ends, for the next plan
    double& seconds;
    ros::Time start = ros::Time::now();
    ~Busy() { seconds = std::max(0.0, (ros::Time::now() - start).toSec()); }
  } measure{busy};
  const Points* mesh = input == BodyInput::kBodyMesh ? &mesh_in : nullptr;
  switch (plan.verdict) {
    case StepClock::Verdict::kStart:
      ROS_INFO("%s: first body frame at %.3f s: simulating from rest", name.c_str(), t_abs);
      break;
    case StepClock::Verdict::kBackwards:
      note_problem("time", fmt::format("body frame at {:.3f} s is {:.3f} s before the previous "
                                       "one (a looping bag?): garments reset",
                                       t_abs, clock->last_stamp() - t_abs));
      ++stats.resets;
      break;
    case StepClock::Verdict::kGap:
      note_problem("time", fmt::format("{:.3f} s since the previous body frame (time/max_gap is "
                                       "{:.3f} s): garments reset",
                                       t_abs - clock->last_stamp(), params.max_gap));
      ++stats.resets;
      break;
    case StepClock::Verdict::kRepeat:
      // Same instant again (another publisher's share of the joints): the newest input is
      // updated; the answer for this stamp was published already.
      history.replace_last(in_q, in_root, in_ext, mesh);
      return;
    case StepClock::Verdict::kStep:
      break;
  }
  if (plan.restart()) {
    restart_simulation();
    if (plan.steps > 0) {
      // Lead-in: from the rest configuration, lead_in_steps steps before the first frame.
      std::vector<Isometry> rest_ext;
      for (const auto& f : model.config.frames) rest_ext.push_back(f.rest_pose);
      history.push(0.0, Eigen::VectorXd::Zero(in_q.size()), model.config.body.rest_root, rest_ext,
                   mesh ? &model.body_rest : nullptr);
    }
  }
  history.push(t_abs - plan.anchor, in_q, in_root, in_ext, mesh);
  if (plan.retimed) {
    history.retime_older(plan.relative_time(0, dt));
    note_problem("lag",
                 fmt::format("body frame at {:.3f} s is {:.3f} s after the last step, more "
                             "than time/max_steps_per_frame ({}) steps: the motion is "
                             "compressed into them (slower than real time: simulated time "
                             "runs slow)",
                             t_abs, t_abs - clock->anchor() - clock->index() * dt, plan.steps));
  }

  good = state;
  bool ok = true;
  std::string failure;
  const auto wall_start = std::chrono::steady_clock::now();
  for (int i = 1; i <= plan.steps && ok; ++i) {
    const double t = plan.relative_time(i, dt);
    history.sample(t, q, root, ext, mesh ? &mesh_at : nullptr);
    pose_body_frame(model, q, root, ext, t, next);
    if (mesh) next.body = mesh_at;
    try {
      sim->step(state, next);
      for (size_t g = 0; g < state.x_curr.size() && ok; ++g) {
        ok = state.last_reports[g].finite && state.x_curr[g].allFinite();
        if (!ok) failure = fmt::format("garment '{}' became non-finite", model.garments[g].name);
      }
    } catch (const Error& e) {
      ok = false;
      failure = e.what();
    }
    if (ok) ++stats.steps;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  stats.step_seconds += wall;
  stats.max_step_seconds =
      std::max(stats.max_step_seconds, plan.steps > 0 ? wall / plan.steps : 0.0);

  if (!ok) {
    state = good;
    rebuild_simulator();  // its body BVHs may be ahead of the restored state
    ++stats.failures;
    ++consecutive_failures;
    note_problem("step", fmt::format("step to {:.3f} s failed ({}): publishing the last good "
                                     "state ({} failure(s) in a row)",
                                     t_abs, failure, consecutive_failures));
    // The answer: the last good state, aged to this stamp; the clock is not advanced.
    publish(stamp, t_abs - (plan.anchor + static_cast<double>(plan.first_index) * dt));
    if (consecutive_failures >= params.max_failures) {
      note_problem("step",
                   fmt::format("{} failed steps in a row: garments reset", consecutive_failures));
      ++stats.resets;
      restart_simulation();
      clock->restart();
    }
    return;
  }
  consecutive_failures = 0;
  stats.sim_seconds += plan.steps * dt;
  clock->commit(t_abs, plan);
  tf_cleared_for_jump = false;
  // Within a microsecond the stamp is the step's own time (stamps are rounded to nanoseconds).
  publish(stamp, std::abs(plan.output_offset) < 1e-6 ? 0.0 : plan.output_offset);
}

}  // namespace hood_cloth
