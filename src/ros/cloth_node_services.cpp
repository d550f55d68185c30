// ClothNode: services (reset, attach/detach pin sets, set material) and dynamic_reconfigure.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "cloth_node_impl.h"
#include "hood_cloth/ros/scene_edit.h"

namespace hood_cloth {
namespace {

std::string garment_names(const SceneModel& model) {
  std::string names;
  for (const auto& g : model.garments) names += (names.empty() ? "" : ", ") + g.name;
  return names;
}

// Garments a request names: one, or every garment for "". Empty when there is no such garment.
std::vector<int> targets(const SceneModel& model, const std::string& garment) {
  std::vector<int> out;
  if (garment.empty()) {
    for (size_t g = 0; g < model.garments.size(); ++g) out.push_back(static_cast<int>(g));
  } else if (const int g = garment_index(model, garment); g >= 0) {
    out.push_back(g);
  }
  return out;
}

}  // namespace

void ClothNode::Impl::setup_services() {
  // dynamic_reconfigure in ~tuning. Knobs not set there start at the scene's values (material:
  // the first garment's); the first callback then applies only what ~tuning/* changed.
  const ros::NodeHandle tnh(pnh, "tuning");
  std::set<std::string> given;
  for (const auto& d : ClothConfig::__getParamDescriptions__()) {
    if (tnh.hasParam(d->name)) given.insert(d->name);
  }
  reconfigure = std::make_unique<dynamic_reconfigure::Server<ClothConfig>>(reconfigure_mutex, tnh);
  ClothConfig scene = ClothConfig::__getDefault__();
  const Material& m = model.garments.front().cloth.material;
  const PhysicsParams& p = model.config.physics;
  const NewtonOptions& n = model.config.newton;
  scene.material_garment = "";
  scene.area_density = m.area_density;
  scene.lame_mu = m.mu;
  scene.lame_lambda = m.lambda;
  scene.bending = m.bending;
  scene.gravity = p.gravity;
  scene.friction_mu = p.friction_mu;
  scene.collision_weight = p.collision_weight;
  scene.collision_eps = p.collision_eps;
  scene.max_iterations = n.max_iterations;
  scene.relative_tolerance = n.relative_tolerance;
  scene.absolute_tolerance = n.absolute_tolerance;
  scene.max_line_search = n.max_line_search;
  scene.exact_hessian_first = n.exact_hessian_first;
  scene.smoothing_iterations = model.config.network.smoothing_iterations;
  scene.strain_limit = model.config.network.strain_limit;
  scene.lift_out_of_body = model.config.network.lift_out_of_body;
  ClothConfig start = scene;
  ClothConfig on_server = ClothConfig::__getDefault__();
  on_server.__fromServer__(tnh);
  const auto keep = [&](const char* key, auto& field, const auto& value) {
    if (given.count(key)) field = value;
  };
  keep("material_garment", start.material_garment, on_server.material_garment);
  keep("area_density", start.area_density, on_server.area_density);
  keep("lame_mu", start.lame_mu, on_server.lame_mu);
  keep("lame_lambda", start.lame_lambda, on_server.lame_lambda);
  keep("bending", start.bending, on_server.bending);
  keep("gravity", start.gravity, on_server.gravity);
  keep("friction_mu", start.friction_mu, on_server.friction_mu);
  keep("collision_weight", start.collision_weight, on_server.collision_weight);
  keep("collision_eps", start.collision_eps, on_server.collision_eps);
  keep("max_iterations", start.max_iterations, on_server.max_iterations);
  keep("relative_tolerance", start.relative_tolerance, on_server.relative_tolerance);
  keep("absolute_tolerance", start.absolute_tolerance, on_server.absolute_tolerance);
  keep("max_line_search", start.max_line_search, on_server.max_line_search);
  keep("exact_hessian_first", start.exact_hessian_first, on_server.exact_hessian_first);
  keep("smoothing_iterations", start.smoothing_iterations, on_server.smoothing_iterations);
  keep("strain_limit", start.strain_limit, on_server.strain_limit);
  keep("lift_out_of_body", start.lift_out_of_body, on_server.lift_out_of_body);
  tuning = scene;
  reconfigure->updateConfig(start);
  reconfigure->setCallback(
      [this](ClothConfig& config, uint32_t level) { on_reconfigure(config, level); });

  // After dynamic_reconfigure, which set_material updates.
  reset_srv = pnh.advertiseService("reset", &Impl::on_reset, this);
  attach_srv = pnh.advertiseService("attach_pins", &Impl::on_attach, this);
  detach_srv = pnh.advertiseService("detach_pins", &Impl::on_detach, this);
  material_srv = pnh.advertiseService("set_material", &Impl::on_set_material, this);
}

bool ClothNode::Impl::on_reset(Reset::Request&, Reset::Response& res) {
  std::lock_guard<std::mutex> lock(mutex);
  restart_simulation();
  clock->restart();
  ++stats.resets;
  res.success = true;
  res.message = "garments at rest; the next body frame restarts the simulation";
  ROS_INFO("%s: reset: %s", name.c_str(), res.message.c_str());
  return true;
}

bool ClothNode::Impl::on_attach(AttachPins::Request& req, AttachPins::Response& res) {
  std::lock_guard<std::mutex> lock(mutex);
  res.success = false;
  const int g = garment_index(model, req.garment);
  if (g < 0) {
    res.message = fmt::format("no garment '{}' (garments: {})", req.garment, garment_names(model));
    return true;
  }
  if (req.frame.empty() || req.frame.front() == '/') {
    res.message = fmt::format("frame '{}': give a tf frame name without a leading '/'", req.frame);
    return true;
  }
  if (!std::isfinite(req.radius) || req.radius < 0) {
    res.message = fmt::format("radius {} m is not finite and >= 0", req.radius);
    return true;
  }
  // The frame's pose at the state's time: from the state for known frames, else from tf.
  int frame = model.frame_index(req.frame);
  Isometry pose = Isometry::Identity();
  if (frame >= 0) {
    pose = state.body.frames[static_cast<size_t>(frame)];
  } else {
    const ros::Time at = clock->started()
                             ? ros::Time(clock->anchor() + state.time)
                             : ros::Time(0);  // before the first body frame: the latest pose
    std::string error;
    if (!lookup(req.frame, at, true, pose, error)) {
      res.message = fmt::format("no transform {} -> {} at {:.3f} s: {}", world_frame, req.frame,
                                at.toSec(), error);
      return true;
    }
  }
  const Points& x = state.x_curr[static_cast<size_t>(g)];
  std::vector<int> vertices;
  for (const int v : req.vertices) {
    if (v < 0 || v >= x.rows()) {
      res.message = fmt::format("vertex {} out of range (garment '{}' has {} vertices)", v,
                                req.garment, x.rows());
      return true;
    }
    vertices.push_back(v);
  }
  if (req.radius > 0) {
    for (Eigen::Index v = 0; v < x.rows(); ++v) {
      if ((x.row(v).transpose() - pose.translation()).norm() <= req.radius) {
        vertices.push_back(static_cast<int>(v));
      }
    }
  }
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  if (vertices.empty()) {
    res.message = fmt::format(
        "no vertices: none given and none within {} m of '{}' at ({:.3f}, "
        "{:.3f}, {:.3f})",
        req.radius, req.frame, pose.translation().x(), pose.translation().y(),
        pose.translation().z());
    return true;
  }
  PinSet pin;
  pin.name = req.name;
  pin.vertices = vertices;
  pin.local.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  const Isometry inverse = pose.inverse();
  for (size_t i = 0; i < vertices.size(); ++i) {
    pin.local.row(static_cast<Eigen::Index>(i)) =
        (inverse * Vec3(x.row(vertices[i]).transpose())).transpose();
  }
  const bool new_frame = frame < 0;
  if (new_frame) frame = add_external_frame(model, req.frame, pose);
  pin.frame = frame;
  try {
    attach_pin_set(model, g, pin);
  } catch (const Error& e) {
    if (new_frame) {
      model.config.frames.pop_back();
      model.frame_names.pop_back();
    }
    res.message = e.what();
    return true;
  }
  if (new_frame) {
    // Every per-frame array of the node grows by the new frame, held at its current pose.
    in_ext.push_back(pose);
    history.add_frame(pose);
    state.body.frames.push_back(pose);
    good.body.frames.push_back(pose);
  }
  update_required_frames();
  rebuild_simulator();
  res.success = true;
  res.vertices = vertices;
  res.message = fmt::format("garment '{}': {} vertices pinned to '{}' as '{}'", req.garment,
                            vertices.size(), req.frame, req.name);
  ROS_INFO("%s: attach_pins: %s", name.c_str(), res.message.c_str());
  return true;
}

bool ClothNode::Impl::on_detach(DetachPins::Request& req, DetachPins::Response& res) {
  std::lock_guard<std::mutex> lock(mutex);
  res.success = false;
  const int g = garment_index(model, req.garment);
  if (g < 0) {
    res.message = fmt::format("no garment '{}' (garments: {})", req.garment, garment_names(model));
    return true;
  }
  try {
    detach_pin_set(model, g, req.name);
  } catch (const Error& e) {
    res.message = e.what();
    return true;
  }
  update_required_frames();
  rebuild_simulator();
  res.success = true;
  res.message = fmt::format("garment '{}': pin set '{}' released", req.garment, req.name);
  ROS_INFO("%s: detach_pins: %s", name.c_str(), res.message.c_str());
  return true;
}

bool ClothNode::Impl::on_set_material(SetMaterial::Request& req, SetMaterial::Response& res) {
  // Lock order everywhere: dynamic_reconfigure's mutex, then the node's.
  boost::recursive_mutex::scoped_lock reconfigure_lock(reconfigure_mutex);
  std::lock_guard<std::mutex> lock(mutex);
  res.success = false;
  const std::vector<int> garments = targets(model, req.garment);
  if (garments.empty()) {
    res.message = fmt::format("no garment '{}' (garments: {})", req.garment, garment_names(model));
    return true;
  }
  Material m;
  m.area_density = req.area_density;
  m.mu = req.lame_mu;
  m.lambda = req.lame_lambda;
  m.bending = req.bending;
  try {
    m.validate(req.garment.empty() ? "set_material" : "set_material '" + req.garment + "'");
    for (const int g : garments) set_garment_material(model, g, m);
  } catch (const Error& e) {
    res.message = e.what();
    return true;
  }
  rebuild_simulator();
  if (req.garment == tuning.material_garment) {
    tuning.area_density = m.area_density;
    tuning.lame_mu = m.mu;
    tuning.lame_lambda = m.lambda;
    tuning.bending = m.bending;
    reconfigure->updateConfig(tuning);
  }
  res.success = true;
  res.message = fmt::format(
      "material of {} set: area density {} kg/m^2, mu {} Pa, lambda {} Pa, "
      "bending {} N*m",
      req.garment.empty() ? "every garment" : "'" + req.garment + "'", m.area_density, m.mu,
      m.lambda, m.bending);
  ROS_INFO("%s: set_material: %s", name.c_str(), res.message.c_str());
  return true;
}

void ClothNode::Impl::on_reconfigure(ClothConfig& config, uint32_t /*level*/) {
  std::lock_guard<std::mutex> lock(mutex);
  bool changed = false;

  // Material: the fields that changed, on the garments `material_garment` names.
  std::vector<int> garments = targets(model, config.material_garment);
  if (garments.empty()) {
    // A material for no garment: refused as a whole, the knobs keep their values.
    ROS_ERROR("%s: ~tuning/material_garment: no garment '%s' (garments: %s); material unchanged",
              name.c_str(), config.material_garment.c_str(), garment_names(model).c_str());
    config.material_garment = tuning.material_garment;
    config.area_density = tuning.area_density;
    config.lame_mu = tuning.lame_mu;
    config.lame_lambda = tuning.lame_lambda;
    config.bending = tuning.bending;
    garments = targets(model, config.material_garment);
  }
  const bool material_edited =
      config.area_density != tuning.area_density || config.lame_mu != tuning.lame_mu ||
      config.lame_lambda != tuning.lame_lambda || config.bending != tuning.bending;
  if (!material_edited && config.material_garment != tuning.material_garment) {
    // A new target alone: show its material.
    const Material& m = model.garments[static_cast<size_t>(garments.front())].cloth.material;
    config.area_density = m.area_density;
    config.lame_mu = m.mu;
    config.lame_lambda = m.lambda;
    config.bending = m.bending;
  } else if (material_edited) {
    // Validate every garment's new material before changing any: all or nothing.
    std::vector<Material> materials;
    try {
      for (const int g : garments) {
        const auto& garment = model.garments[static_cast<size_t>(g)];
        Material m = garment.cloth.material;
        if (config.area_density != tuning.area_density) m.area_density = config.area_density;
        if (config.lame_mu != tuning.lame_mu) m.mu = config.lame_mu;
        if (config.lame_lambda != tuning.lame_lambda) m.lambda = config.lame_lambda;
        if (config.bending != tuning.bending) m.bending = config.bending;
        m.validate(fmt::format("~tuning material of garment '{}'", garment.name));
        materials.push_back(m);
      }
      for (size_t i = 0; i < garments.size(); ++i) {
        set_garment_material(model, garments[i], materials[i]);
      }
      changed = true;
    } catch (const Error& e) {
      ROS_ERROR("%s: %s", name.c_str(), e.what());
      config.area_density = tuning.area_density;
      config.lame_mu = tuning.lame_mu;
      config.lame_lambda = tuning.lame_lambda;
      config.bending = tuning.bending;
    }
  }

  // Physics constants of the potential.
  PhysicsParams physics = model.config.physics;
  physics.gravity = config.gravity;
  physics.friction_mu = config.friction_mu;
  physics.collision_weight = config.collision_weight;
  physics.collision_eps = config.collision_eps;
  const PhysicsParams& now = model.config.physics;
  if (physics.gravity != now.gravity || physics.friction_mu != now.friction_mu ||
      physics.collision_weight != now.collision_weight ||
      physics.collision_eps != now.collision_eps) {
    try {
      physics.validate("~tuning physics");
      model.config.physics = physics;
      changed = true;
    } catch (const Error& e) {
      ROS_ERROR("%s: %s", name.c_str(), e.what());
      config.gravity = now.gravity;
      config.friction_mu = now.friction_mu;
      config.collision_weight = now.collision_weight;
      config.collision_eps = now.collision_eps;
    }
  }

  // Newton solver.
  NewtonOptions newton = model.config.newton;
  newton.max_iterations = config.max_iterations;
  newton.relative_tolerance = config.relative_tolerance;
  newton.absolute_tolerance = config.absolute_tolerance;
  newton.max_line_search = config.max_line_search;
  newton.exact_hessian_first = config.exact_hessian_first;
  const NewtonOptions& was = model.config.newton;
  if (newton.max_iterations != was.max_iterations ||
      newton.relative_tolerance != was.relative_tolerance ||
      newton.absolute_tolerance != was.absolute_tolerance ||
      newton.max_line_search != was.max_line_search ||
      newton.exact_hessian_first != was.exact_hessian_first) {
    try {
      newton.validate("~tuning solver");
      model.config.newton = newton;
      changed = true;
    } catch (const Error& e) {
      ROS_ERROR("%s: %s", name.c_str(), e.what());
      config.max_iterations = was.max_iterations;
      config.relative_tolerance = was.relative_tolerance;
      config.absolute_tolerance = was.absolute_tolerance;
      config.max_line_search = was.max_line_search;
      config.exact_hessian_first = was.exact_hessian_first;
    }
  }
  // The network's step corrections, read by every step; the smoother is sized at the
  // simulator's construction, so a new iteration count rebuilds it.
  NetworkSolverConfig& network = model.config.network;
  if (config.smoothing_iterations != network.smoothing_iterations) changed = true;
  if (config.strain_limit != network.strain_limit ||
      config.lift_out_of_body != network.lift_out_of_body ||
      config.smoothing_iterations != network.smoothing_iterations) {
    network.smoothing_iterations = config.smoothing_iterations;  // kept in [0, 100]
    network.strain_limit = config.strain_limit;  // dynamic_reconfigure keeps it in [0, 10]
    network.lift_out_of_body = config.lift_out_of_body;
    const std::string corrections = network.describe_step_corrections();
    ROS_INFO("%s: ~tuning: the network's step now: %s%s", name.c_str(),
             corrections.empty() ? "as predicted" : corrections.c_str(),
             model.network ? "" : " (no effect: the Newton solver runs)");
  }
  if (changed) {
    rebuild_simulator();
    ROS_INFO("%s: ~tuning applied", name.c_str());
  }
  tuning = config;
}

}  // namespace hood_cloth
