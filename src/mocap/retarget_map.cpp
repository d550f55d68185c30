// Reading retargeting maps (config/retarget/*.yaml) with yaml-cpp; every error names the file
// and line.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include "hood_cloth/mocap/retarget.h"

namespace hood_cloth {
namespace {

class MapReader {
 public:
  explicit MapReader(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& reason) const {
    const YAML::Mark mark = node.Mark();
    if (mark.line >= 0)
      throw RetargetError(fmt::format("{}:{}: {}", source_, mark.line + 1, reason));
    throw RetargetError(fmt::format("{}: {}", source_, reason));
  }
  int line(const YAML::Node& node) const { return node.Mark().line + 1; }

  void require_map(const YAML::Node& node, const std::string& what) const {
    if (!node.IsMap()) fail(node, fmt::format("{} must be a mapping", what));
  }

  // Unknown keys are errors: a misspelt option would otherwise be ignored silently.
  void check_keys(const YAML::Node& node, std::initializer_list<const char*> allowed,
                  const std::string& what) const {
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(kv.first, fmt::format("{}: unknown key '{}' (expected one of: {})", what, key, list));
      }
    }
  }

  std::string text(const YAML::Node& parent, const char* key, const std::string& what,
                   bool required) const {
    const YAML::Node n = parent[key];
    if (!n) {
      if (required) fail(parent, fmt::format("{}: missing '{}'", what, key));
      return {};
    }
    if (!n.IsScalar()) fail(n, fmt::format("{}: '{}' must be a name", what, key));
    return n.as<std::string>();
  }

  double number(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, fmt::format("{} must be a number", what));
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, fmt::format("{} must be a number, got '{}'", what, n.as<std::string>()));
    }
    if (!std::isfinite(v)) fail(n, fmt::format("{} must be finite", what));
    return v;
  }

  Vec3 vec3(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 3)
      fail(n, fmt::format("{} must be a list of 3 numbers", what));
    return Vec3(number(n[0], what), number(n[1], what), number(n[2], what));
  }

  std::vector<std::string> pair(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 2)
      fail(n, fmt::format("{} must be a list of 2 names", what));
    return {n[0].as<std::string>(), n[1].as<std::string>()};
  }

  RetargetBone bone(const YAML::Node& n, const std::string& what) const {
    require_map(n, what);
    check_keys(n,
               {"link", "bvh", "bvh_tip", "link_tip", "link_direction", "lateral", "hinge",
                "twist_weight"},
               what);
    RetargetBone b;
    b.line = line(n);
    b.link = text(n, "link", what, true);
    const std::string named = fmt::format("{} (link '{}')", what, b.link);
    b.bvh = text(n, "bvh", named, true);
    b.bvh_tip = text(n, "bvh_tip", named, true);
    b.link_tip = text(n, "link_tip", named, false);
    if (n["link_direction"]) {
      if (!b.link_tip.empty())
        fail(n, fmt::format("{}: give link_tip or link_direction, not both", named));
      b.link_direction = vec3(n["link_direction"], named + ": link_direction");
      if (b.link_direction.norm() < 1e-12)
        fail(n["link_direction"], named + ": link_direction is zero");
    } else if (b.link_tip.empty()) {
      fail(n, fmt::format("{}: missing 'link_tip' or 'link_direction'", named));
    }
    if (const YAML::Node lat = n["lateral"]) {
      require_map(lat, named + ": lateral");
      check_keys(lat, {"bvh", "link"}, named + ": lateral");
      if (!lat["bvh"] || !lat["link"]) fail(lat, named + ": lateral needs 'bvh' and 'link' pairs");
      b.bvh_lateral = pair(lat["bvh"], named + ": lateral bvh");
      b.link_lateral = pair(lat["link"], named + ": lateral link");
    }
    b.hinge = text(n, "hinge", named, false);
    if (n["twist_weight"]) {
      b.twist_weight = number(n["twist_weight"], named + ": twist_weight");
      if (!(b.twist_weight >= 0 && b.twist_weight <= 1)) {
        fail(n["twist_weight"], named + ": twist_weight must be in [0, 1]");
      }
    }
    if (!b.hinge.empty() && !b.bvh_lateral.empty()) {
      fail(n, fmt::format("{}: give lateral or hinge, not both", named));
    }
    return b;
  }

  // Row of the body-from-BVH rotation for one body axis: "x", "-y", ...
  Vec3 axis(const YAML::Node& axes, const char* key) const {
    const std::string v = text(axes, key, "bvh axes", true);
    const bool negative = !v.empty() && v[0] == '-';
    const std::string a = v.substr(negative || (!v.empty() && v[0] == '+') ? 1 : 0);
    Vec3 row = Vec3::Zero();
    if (a == "x") {
      row.x() = 1;
    } else if (a == "y") {
      row.y() = 1;
    } else if (a == "z") {
      row.z() = 1;
    } else {
      fail(axes[key], fmt::format("bvh axes: {}: '{}' is not one of x, y, z, -x, -y, -z", key, v));
    }
    return negative ? Vec3(-row) : row;
  }

 private:
  const std::string& source_;
};

Mat3 rpy_rotation(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

std::vector<std::string> names(const MapReader& r, const YAML::Node& parent, const char* key,
                               const std::string& what) {
  const YAML::Node n = parent[key];
  if (!n) r.fail(parent, fmt::format("{}: missing '{}'", what, key));
  if (!n.IsSequence() || n.size() == 0)
    r.fail(n, fmt::format("{}: '{}' must be a non-empty list of links", what, key));
  std::vector<std::string> out;
  for (const auto& item : n) {
    if (!item.IsScalar()) r.fail(item, fmt::format("{}: '{}' must list link names", what, key));
    out.push_back(item.as<std::string>());
  }
  return out;
}

// clearance: {margin, smoothing, max_angle,
//             rules: [{joint, direction, links, obstacles, ignore_within, margin}]}
void read_clearance(const MapReader& r, const YAML::Node& c, ClearanceConfig& out) {
  r.require_map(c, "clearance");
  r.check_keys(c, {"margin", "smoothing", "max_angle", "rules"}, "clearance");
  if (c["margin"]) out.margin = r.number(c["margin"], "clearance margin");
  if (c["smoothing"]) out.smoothing = r.number(c["smoothing"], "clearance smoothing");
  if (c["max_angle"]) out.max_angle = r.number(c["max_angle"], "clearance max_angle");
  if (!(out.smoothing >= 0)) r.fail(c["smoothing"], "clearance smoothing must be >= 0 (s)");
  if (!(out.max_angle > 0)) r.fail(c["max_angle"], "clearance max_angle must be > 0 (rad)");
  const YAML::Node rules = c["rules"];
  if (!rules || !rules.IsSequence()) r.fail(c, "clearance: 'rules' must be a list");
  for (const auto& n : rules) {
    r.require_map(n, "a clearance rule");
    r.check_keys(n, {"joint", "direction", "links", "obstacles", "ignore_within", "margin"},
                 "a clearance rule");
    ClearanceRule rule;
    rule.line = r.line(n);
    rule.joint = r.text(n, "joint", "a clearance rule", true);
    const std::string what = fmt::format("clearance rule '{}'", rule.joint);
    if (n["direction"]) {
      rule.direction = r.number(n["direction"], what + " direction");
      if (rule.direction != 1.0 && rule.direction != -1.0)
        r.fail(n["direction"], what + ": direction must be 1 or -1");
    }
    rule.links = names(r, n, "links", what);
    rule.obstacles = names(r, n, "obstacles", what);
    if (n["ignore_within"]) {
      rule.ignore_within = r.number(n["ignore_within"], what + " ignore_within");
      if (!(rule.ignore_within >= 0))
        r.fail(n["ignore_within"], what + ": ignore_within must be >= 0 (m)");
    }
    if (n["margin"]) rule.margin = r.number(n["margin"], what + " margin");
    out.rules.push_back(rule);
  }
}

}  // namespace

RetargetMap RetargetMap::from_yaml_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RetargetError(fmt::format("{}: cannot open the retargeting map", path));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw RetargetError(fmt::format("{}: cannot read the retargeting map", path));
  return from_yaml_string(text.str(), path);
}

RetargetMap RetargetMap::from_yaml_string(const std::string& yaml, const std::string& source) {
  YAML::Node doc;
  try {
    doc = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw RetargetError(fmt::format("{}:{}: YAML error: {}", source, e.mark.line + 1, e.msg));
  }
  const MapReader r(source);
  RetargetMap map;
  map.source = source;
  try {
    r.require_map(doc, "the retargeting map");
    r.check_keys(doc,
                 {"name", "description", "bvh", "root", "bones", "scale_reference", "root_scale",
                  "floor", "sole_points", "align_start", "rest_root", "limits", "clearance"},
                 "the retargeting map");
    const YAML::Node bvh = doc["bvh"];
    if (!bvh) r.fail(doc, "missing 'bvh' (units and axes of the BVH files)");
    r.require_map(bvh, "bvh");
    r.check_keys(bvh, {"units", "axes"}, "bvh");
    if (bvh["units"]) {
      map.bvh_units = r.number(bvh["units"], "bvh units");
      if (!(map.bvh_units > 0)) r.fail(bvh["units"], "bvh units must be > 0 (metres per unit)");
    }
    const YAML::Node axes = bvh["axes"];
    if (!axes) r.fail(bvh, "bvh: missing 'axes' (e.g. {forward: z, left: x, up: y})");
    r.require_map(axes, "bvh axes");
    r.check_keys(axes, {"forward", "left", "up"}, "bvh axes");
    map.bvh_to_body.row(0) = r.axis(axes, "forward").transpose();
    map.bvh_to_body.row(1) = r.axis(axes, "left").transpose();
    map.bvh_to_body.row(2) = r.axis(axes, "up").transpose();
    const double det = map.bvh_to_body.determinant();
    if (std::abs(std::abs(det) - 1) > 1e-9) {
      r.fail(axes, "bvh axes: forward, left and up must be three different axes");
    }
    if (det < 0) {
      r.fail(axes,
             "bvh axes: forward, left, up form a left-handed frame (it would mirror the "
             "motion); BVH files are right-handed");
    }

    if (!doc["root"]) r.fail(doc, "missing 'root' (the bone driving the URDF root link)");
    map.root = r.bone(doc["root"], "root");
    const YAML::Node bones = doc["bones"];
    if (bones) {
      if (!bones.IsSequence()) r.fail(bones, "bones must be a list");
      for (size_t i = 0; i < bones.size(); ++i) {
        map.bones.push_back(r.bone(bones[i], fmt::format("bones[{}]", i)));
      }
    }

    if (const YAML::Node s = doc["scale_reference"]) {
      if (doc["root_scale"]) r.fail(s, "give scale_reference or root_scale, not both");
      r.require_map(s, "scale_reference");
      r.check_keys(s, {"bvh", "link"}, "scale_reference");
      map.scale_bvh = r.text(s, "bvh", "scale_reference", true);
      map.scale_link = r.text(s, "link", "scale_reference", true);
    } else if (const YAML::Node rs = doc["root_scale"]) {
      map.root_scale = r.number(rs, "root_scale");
      if (!(map.root_scale > 0)) r.fail(rs, "root_scale must be > 0");
    }
    if (const YAML::Node f = doc["floor"]) {
      if (f.IsScalar() && f.as<std::string>() == "auto") {
        map.floor_auto = true;
      } else {
        map.floor_auto = false;
        map.floor_offset = r.number(f, "floor ('auto' or a height offset in m)");
      }
    }
    if (const YAML::Node soles = doc["sole_points"]) {
      if (!soles.IsSequence()) r.fail(soles, "sole_points must be a list");
      for (size_t i = 0; i < soles.size(); ++i) {
        const std::string what = fmt::format("sole_points[{}]", i);
        r.require_map(soles[i], what);
        r.check_keys(soles[i], {"link", "point"}, what);
        SolePoint p;
        p.link = r.text(soles[i], "link", what, true);
        if (!soles[i]["point"]) r.fail(soles[i], what + ": missing 'point'");
        p.point = r.vec3(soles[i]["point"], what + ": point");
        map.sole_points.push_back(p);
      }
    }
    if (map.floor_auto && map.sole_points.empty() && doc["floor"]) {
      r.fail(doc["floor"], "floor: auto needs sole_points");
    }
    if (map.sole_points.empty()) map.floor_auto = false;
    if (const YAML::Node a = doc["align_start"]) {
      try {
        map.align_start = a.as<bool>();
      } catch (const YAML::Exception&) {
        r.fail(a, "align_start must be true or false");
      }
    }
    if (const YAML::Node rr = doc["rest_root"]) {
      r.require_map(rr, "rest_root");
      r.check_keys(rr, {"xyz", "rpy"}, "rest_root");
      if (rr["xyz"]) map.rest_root.translation() = r.vec3(rr["xyz"], "rest_root xyz");
      if (rr["rpy"]) map.rest_root.linear() = rpy_rotation(r.vec3(rr["rpy"], "rest_root rpy"));
    }
    if (const YAML::Node limits = doc["limits"]) {
      r.require_map(limits, "limits");
      for (const auto& kv : limits) {
        const std::string joint = kv.first.as<std::string>();
        const std::string what = fmt::format("limits of '{}'", joint);
        if (!kv.second.IsSequence() || kv.second.size() != 2) {
          r.fail(kv.second, what + " must be [lower, upper]");
        }
        const double lo = r.number(kv.second[0], what);
        const double hi = r.number(kv.second[1], what);
        if (!(lo <= hi)) r.fail(kv.second, what + ": lower > upper");
        map.limits[joint] = {lo, hi};
      }
    }
    if (const YAML::Node c = doc["clearance"]) read_clearance(r, c, map.clearance);
  } catch (const YAML::Exception& e) {
    throw RetargetError(fmt::format("{}:{}: {}", source, e.mark.line + 1, e.msg));
  }
  return map;
}

}  // namespace hood_cloth
