#include "hood_cloth/ros/node_params.h"

#include <fmt/format.h>

#include <cmath>
#include <set>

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

}  // namespace hood_cloth
