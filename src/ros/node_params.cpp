#include "hood_cloth/ros/node_params.h"

#include <fmt/format.h>
#include <hood_cloth/ClothConfig.h>

#include <boost/any.hpp>
#include <cmath>
#include <set>

#include "hood_cloth/body/resource.h"

namespace hood_cloth {
namespace {

const char* type_name(XmlRpc::XmlRpcValue::Type type) {
  switch (type) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "a boolean";
    case XmlRpc::XmlRpcValue::TypeInt:
      return "an integer";
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "a number";
    case XmlRpc::XmlRpcValue::TypeString:
      return "a string";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a mapping";
    default:
      return "another type";
  }
}

// One mapping of parameters: typed reads that name the key, and a check for unknown keys.
class Section {
 public:
  Section(const XmlRpc::XmlRpcValue& value, std::string where, std::set<std::string> allowed,
          const std::set<std::string>& skipped = {})
      : value_(value), where_(std::move(where)) {
    if (value_.getType() == XmlRpc::XmlRpcValue::TypeInvalid) return;  // nothing given
    if (value_.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      fail("", fmt::format("expected a mapping, got {}", type_name(value_.getType())));
    }
    for (auto it = value_.begin(); it != value_.end(); ++it) {
      if (allowed.count(it->first) || skipped.count(it->first)) continue;
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(it->first, fmt::format("unknown parameter (known here: {})", list));
    }
  }

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const {
    throw ParamError(fmt::format("{}{}: {}", where_, key.empty() ? "" : "/" + key, reason));
  }
  std::string key_path(const std::string& key) const { return where_ + "/" + key; }

  const XmlRpc::XmlRpcValue* find(const std::string& key) const {
    if (value_.getType() != XmlRpc::XmlRpcValue::TypeStruct || !value_.hasMember(key)) {
      return nullptr;
    }
    return &value_[key];
  }
  Section sub(const std::string& key, std::set<std::string> allowed) const {
    static const XmlRpc::XmlRpcValue kNone;
    const auto* v = find(key);
    return Section(v ? *v : kNone, key_path(key), std::move(allowed));
  }

  void read(const std::string& key, std::string& out) const {
    if (const auto* v = find(key)) {
      if (v->getType() != XmlRpc::XmlRpcValue::TypeString) wrong(key, *v, "a string");
      out = static_cast<const std::string&>(*v);
    }
  }
  void read(const std::string& key, bool& out) const {
    if (const auto* v = find(key)) {
      if (v->getType() != XmlRpc::XmlRpcValue::TypeBoolean) wrong(key, *v, "a boolean");
      out = static_cast<const bool&>(*v);
    }
  }
  void read(const std::string& key, int& out, int lo, int hi) const {
    if (const auto* v = find(key)) {
      if (v->getType() != XmlRpc::XmlRpcValue::TypeInt) wrong(key, *v, "an integer");
      out = static_cast<const int&>(*v);
    }
    if (out < lo || out > hi) fail(key, fmt::format("{} is not in [{}, {}]", out, lo, hi));
  }
  void read(const std::string& key, double& out, double lo, double hi) const {
    if (const auto* v = find(key)) {
      if (v->getType() == XmlRpc::XmlRpcValue::TypeInt) {
        out = static_cast<const int&>(*v);  // YAML "1" for "1.0"
      } else if (v->getType() == XmlRpc::XmlRpcValue::TypeDouble) {
        out = static_cast<const double&>(*v);
      } else {
        wrong(key, *v, "a number");
      }
    }
    if (!std::isfinite(out) || out < lo || out > hi) {
      fail(key, fmt::format("{} is not in [{}, {}]", out, lo, hi));
    }
  }

 private:
  [[noreturn]] void wrong(const std::string& key, const XmlRpc::XmlRpcValue& v,
                          const char* expected) const {
    fail(key, fmt::format("expected {}, got {}", expected, type_name(v.getType())));
  }
  const XmlRpc::XmlRpcValue& value_;
  std::string where_;
};

// ~tuning is read by dynamic_reconfigure, which ignores a misspelt knob and clamps an
// out-of-range one without a word; the node checks the start values against cfg/Cloth.cfg first.
void check_tuning(const Section& top) {
  const auto& knobs = ClothConfig::__getParamDescriptions__();
  std::set<std::string> names;
  for (const auto& d : knobs) names.insert(d->name);
  const Section tuning = top.sub("tuning", names);
  for (const auto& d : knobs) {
    if (!tuning.find(d->name)) continue;
    boost::any lo, hi;
    d->getValue(ClothConfig::__getMin__(), lo);
    d->getValue(ClothConfig::__getMax__(), hi);
    if (d->type == "double") {
      double v = 0.0;
      tuning.read(d->name, v, boost::any_cast<double>(lo), boost::any_cast<double>(hi));
    } else if (d->type == "int") {
      int v = 0;
      tuning.read(d->name, v, boost::any_cast<int>(lo), boost::any_cast<int>(hi));
    } else if (d->type == "bool") {
      bool v = false;
      tuning.read(d->name, v);
    } else {
      std::string v;
      tuning.read(d->name, v);
    }
  }
}

}  // namespace

const char* to_string(BodyInput input) {
  switch (input) {
    case BodyInput::kJointStates:
      return "joint_states";
    case BodyInput::kBodyMesh:
      return "body_mesh";
    case BodyInput::kTf:
      return "tf";
  }
  return "?";
}

NodeParams NodeParams::from_xmlrpc(const XmlRpc::XmlRpcValue& ns, const std::string& where) {
  NodeParams p;
  const Section top(ns, where, {"scene", "solver", "weights", "threads", "body", "time", "output"},
                    {"tuning", "diagnostic_period"});
  check_tuning(top);
  top.read("scene", p.scene);
  if (p.scene.empty()) top.fail("scene", "required: the scene YAML (path or package:// URI)");
  top.read("solver", p.solver);
  if (!p.solver.empty() && p.solver != "newton" && p.solver != "network") {
    top.fail("solver",
             fmt::format("'{}' is not one of newton, network (or empty: the scene's)", p.solver));
  }
  top.read("weights", p.weights);
  top.read("threads", p.threads, -1, 1024);

  const Section body =
      top.sub("body", {"input", "urdf_param", "joint_states_topic", "mesh_topic", "world_frame",
                       "root_frame", "trigger_frame", "tf_timeout", "queue_size"});
  std::string input = "auto";
  body.read("input", input);
  if (input == "auto") {
    p.body_input_auto = true;
  } else {
    p.body_input_auto = false;
    if (input == "joint_states") {
      p.body_input = BodyInput::kJointStates;
    } else if (input == "body_mesh") {
      p.body_input = BodyInput::kBodyMesh;
    } else if (input == "tf") {
      p.body_input = BodyInput::kTf;
    } else {
      body.fail("input",
                fmt::format("'{}' is not one of auto, joint_states, body_mesh, tf", input));
    }
  }
  body.read("urdf_param", p.urdf_param);
  body.read("joint_states_topic", p.joint_states_topic);
  body.read("mesh_topic", p.body_mesh_topic);
  if (p.body_mesh_topic.empty()) body.fail("mesh_topic", "must not be empty");
  body.read("world_frame", p.world_frame);
  body.read("root_frame", p.root_frame);
  body.read("trigger_frame", p.trigger_frame);
  body.read("tf_timeout", p.tf_timeout, 0.0, 10.0);
  body.read("queue_size", p.queue_size, 1, 10000);

  const Section time = top.sub("time", {"step_tolerance", "max_gap", "lead_in_steps",
                                        "max_failures", "max_steps_per_frame"});
  time.read("step_tolerance", p.step_tolerance, 0.0, 0.5);
  time.read("max_gap", p.max_gap, 1e-3, 3600.0);
  time.read("lead_in_steps", p.lead_in_steps, 0, 100000);
  time.read("max_failures", p.max_failures, 1, 1000000);
  time.read("max_steps_per_frame", p.max_steps_per_frame, 0, 100000);

  const Section out = top.sub(
      "output", {"namespace", "marker", "mesh", "points", "strain_color_max", "lazy_subscribe"});
  out.read("namespace", p.output_ns);
  out.read("marker", p.publish_marker);
  out.read("mesh", p.publish_mesh);
  out.read("points", p.publish_points);
  out.read("strain_color_max", p.strain_color_max, 1e-6, 100.0);
  out.read("lazy_subscribe", p.lazy_subscribe);
  return p;
}

SceneConfig load_node_scene(const NodeParams& params, const std::string& base_dir,
                            const std::map<std::string, std::string>& packages,
                            const std::string& where) {
  std::string scene_path;
  try {
    scene_path = ResourceResolver(base_dir, packages).resolve(params.scene);
  } catch (const Error& e) {
    throw ParamError(fmt::format("{}/scene: {}", where, e.what()));
  }
  SceneConfig config = SceneConfig::load(scene_path);
  try {
    override_solver(config, params.solver, params.weights, base_dir,
                    fmt::format("{}/solver, {}/weights", where, where));
  } catch (const SceneError& e) {
    throw ParamError(e.what());
  }
  if (params.threads >= 0) config.network.threads = params.threads;
  if (params.max_gap <= config.dt) {
    throw ParamError(fmt::format("{}/time/max_gap: {} s must exceed the dt of the scene {} ({} s)",
                                 where, params.max_gap, scene_path, config.dt));
  }
  return config;
}

BodyInput node_body_input(const NodeParams& params, const SceneConfig& config,
                          const std::string& where) {
  const std::string& type = config.body.type;
  const BodyInput input = params.body_input_auto ? (type == "urdf" ? BodyInput::kJointStates
                                                    : type == "mesh_sequence" ? BodyInput::kBodyMesh
                                                                              : BodyInput::kTf)
                                                 : params.body_input;
  const bool compatible = (input == BodyInput::kJointStates && type == "urdf") ||
                          (input == BodyInput::kBodyMesh && type != "urdf") ||
                          (input == BodyInput::kTf && type == "none");
  if (!compatible) {
    throw ParamError(fmt::format(
        "{}/body/input: '{}' does not fit the scene {} whose body.type is '{}' (joint_states "
        "needs a urdf body, body_mesh a mesh_sequence or none, tf none)",
        where, to_string(input), config.path, type));
  }
  return input;
}

}  // namespace hood_cloth
