#include "hood_cloth/sim/scene_config.h"

#include "hood_cloth/body/resource.h"

#include <fmt/format.h>
#include <fmt/printf.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace hood_cloth {
namespace fs = std::filesystem;
namespace {

// Context for error messages: the file and the key path being read.
struct Where {
  std::string file;
  std::string key;
  Where sub(const std::string& k) const { return {file, key.empty() ? k : key + "." + k}; }
  [[noreturn]] void fail(const std::string& reason) const {
    throw SceneError(fmt::format("{}: {}: {}", file, key.empty() ? "(top level)" : key, reason));
  }
};

void check_keys(const YAML::Node& node, const Where& where, const std::set<std::string>& allowed) {
  if (!node.IsMap()) where.fail("expected a mapping");
  for (const auto& kv : node) {
    if (!kv.first.IsScalar())
      where.fail(fmt::format("a key is not a string: '{}'", YAML::Dump(kv.first)));
    const auto key = kv.first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      where.fail(fmt::format("unknown key '{}' (allowed: {})", key, list));
    }
  }
}

template <typename T>
T read(const YAML::Node& node, const Where& where) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    where.fail(fmt::format("cannot read '{}' as a {}", YAML::Dump(node),
                           std::is_same_v<T, std::string> ? "string"
                           : std::is_same_v<T, bool>      ? "boolean"
                           : std::is_integral_v<T>        ? "integer"
                                                          : "number"));
  }
}

template <typename T>
void read_opt(const YAML::Node& parent, const std::string& key, const Where& where, T& out) {
  if (parent[key]) out = read<T>(parent[key], where.sub(key));
}

Isometry read_pose(const YAML::Node& node, const Where& where) {
  check_keys(node, where, {"xyz", "rpy"});
  Isometry pose = Isometry::Identity();
  auto vec3 = [&](const char* key) {
    Vec3 v = Vec3::Zero();
    if (!node[key]) return v;
    const auto w = where.sub(key);
    if (!node[key].IsSequence() || node[key].size() != 3) w.fail("expected a list of 3 numbers");
    for (int i = 0; i < 3; ++i) v[i] = read<double>(node[key][i], w);
    if (!v.allFinite()) w.fail("values must be finite");
    return v;
  };
  const Vec3 xyz = vec3("xyz"), rpy = vec3("rpy");
  pose.translation() = xyz;
  // URDF convention: fixed-axis roll, pitch, yaw = R = Rz(yaw) Ry(pitch) Rx(roll).
  pose.linear() =
      (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
          .toRotationMatrix();
  return pose;
}

void read_material(const YAML::Node& node, const Where& where, Material& m) {
  check_keys(node, where, {"area_density", "mu", "lambda", "bending"});
  read_opt(node, "area_density", where, m.area_density);
  read_opt(node, "mu", where, m.mu);
  read_opt(node, "lambda", where, m.lambda);
  read_opt(node, "bending", where, m.bending);
}

YAML::Node load_yaml(const std::string& path) {
  if (!fs::exists(path)) throw SceneError(fmt::format("{}: file not found", path));
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw SceneError(fmt::format("{}: not valid YAML: {}", path, e.what()));
  }
}

// Paths in a scene file: package://, file://, absolute, or relative to the file's folder.
struct Resolver {
  std::string base_dir;
  std::map<std::string, std::string> packages;
  std::string operator()(const YAML::Node& node, const Where& where) const {
    const auto uri = read<std::string>(node, where);
    if (uri.empty()) where.fail("path is empty");
    try {
      return ResourceResolver(base_dir, packages).resolve(uri);
    } catch (const Error& e) {
      where.fail(e.what());
    }
  }
};

// body.mesh_pattern: a printf pattern of files (box_%04d.obj), its folder resolved as a path
// (package://, relative to the scene file...) through the file of its frame 0, else frame 1.
std::string resolve_pattern(const YAML::Node& node, const Where& body, const Resolver& resolve) {
  const Where where = body.sub("mesh_pattern");
  const auto pattern = read<std::string>(node, where);
  const std::string name = fs::path(pattern).filename().string();
  // One integer conversion, a width of two digits at most (a wider one makes huge names). The
  // length check comes first: libstdc++'s regex recurses per character.
  static const std::regex kOneInteger(R"(^([^%]|%%)*%0?[0-9]?[0-9]?[diu]([^%]|%%)*$)");
  if (name.size() > 255 || !std::regex_match(name, kOneInteger)) {
    where.fail(fmt::format("'{}': the file name needs exactly one integer conversion such as %04d",
                           pattern));
  }
  std::string first_error;
  for (const int frame : {0, 1}) {
    std::string file;
    try {
      file = fmt::sprintf(pattern, frame);
    } catch (const fmt::format_error& e) {
      where.fail(fmt::format("'{}': not a printf pattern of one integer: {}", pattern, e.what()));
    }
    try {
      const std::string found = ResourceResolver(resolve.base_dir, resolve.packages).resolve(file);
      return (fs::path(found).parent_path() / name).string();
    } catch (const Error& e) {
      if (first_error.empty()) first_error = e.what();
    }
  }
  where.fail(fmt::format("'{}': no file for frame 0 or 1: {}", pattern, first_error));
}

void read_garment_keys(const YAML::Node& node, const Where& where, const Resolver& resolve,
                       GarmentConfig& g) {
  read_opt(node, "name", where, g.name);
  if (node["mesh"]) g.mesh = resolve(node["mesh"], where.sub("mesh"));
  read_opt(node, "mesh_scale", where, g.mesh_scale);
  if (node["material"]) read_material(node["material"], where.sub("material"), g.material);
  if (node["pins"]) {
    const auto pw = where.sub("pins");
    if (!node["pins"].IsSequence()) pw.fail("expected a list of pin sets");
    g.pins.clear();
    for (size_t i = 0; i < node["pins"].size(); ++i) {
      const auto& p = node["pins"][i];
      const auto w = pw.sub(std::to_string(i));
      check_keys(p, w, {"name", "frame", "vertices", "outside_body"});
      PinSetConfig pin;
      read_opt(p, "name", w, pin.name);
      read_opt(p, "frame", w, pin.frame);
      read_opt(p, "outside_body", w, pin.outside_body);
      if (!p["vertices"] || !p["vertices"].IsSequence()) w.fail("'vertices' must be a list");
      for (const auto& v : p["vertices"]) pin.vertices.push_back(read<int>(v, w.sub("vertices")));
      g.pins.push_back(std::move(pin));
    }
  }
}

const std::set<std::string> kGarmentKeys = {"name", "mesh", "mesh_scale", "material", "pins"};

}  // namespace

std::string find_package_root(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::absolute(path, ec);
  if (!fs::is_directory(p)) p = p.parent_path();
  for (; !p.empty(); p = p.parent_path()) {
    if (fs::exists(p / "package.xml")) return p.string();
    if (p == p.root_path()) break;
  }
  return "";
}

namespace {

// The scene of a parsed YAML document, as if read from `path`.
SceneConfig scene_from_yaml(const YAML::Node& root, const std::string& path) {
  SceneConfig cfg;
  cfg.path = path;
  const Where top{path, ""};
  check_keys(root, top,
             {"name", "dt", "body", "garments", "frames", "frames_motion", "physics", "solver",
              "rest", "fallback"});
  cfg.package_root = find_package_root(path);
  Resolver resolve{fs::absolute(path).parent_path().string(), {}};
  if (!cfg.package_root.empty()) resolve.packages["hood_cloth"] = cfg.package_root;

  read_opt(root, "name", top, cfg.name);
  read_opt(root, "dt", top, cfg.dt);

  if (root["body"]) {
    const auto& b = root["body"];
    const auto w = top.sub("body");
    check_keys(b, w,
               {"type", "urdf", "prefer_collision", "motion", "joint_states_topic", "world_frame",
                "root_frame", "rest_root", "mesh_pattern", "mesh_fps"});
    read_opt(b, "type", w, cfg.body.type);
    if (b["urdf"]) cfg.body.urdf = resolve(b["urdf"], w.sub("urdf"));
    read_opt(b, "prefer_collision", w, cfg.body.prefer_collision);
    if (b["motion"]) cfg.body.motion = resolve(b["motion"], w.sub("motion"));
    read_opt(b, "joint_states_topic", w, cfg.body.joint_states_topic);
    read_opt(b, "world_frame", w, cfg.body.world_frame);
    read_opt(b, "root_frame", w, cfg.body.root_frame);
    if (b["rest_root"]) cfg.body.rest_root = read_pose(b["rest_root"], w.sub("rest_root"));
    if (b["mesh_pattern"]) cfg.body.mesh_pattern = resolve_pattern(b["mesh_pattern"], w, resolve);
    read_opt(b, "mesh_fps", w, cfg.body.mesh_fps);
  } else {
    cfg.body.type = "none";
  }

  if (root["frames"]) {
    const auto w = top.sub("frames");
    if (!root["frames"].IsSequence()) w.fail("expected a list of frames");
    for (size_t i = 0; i < root["frames"].size(); ++i) {
      const auto& f = root["frames"][i];
      const auto fw = w.sub(std::to_string(i));
      check_keys(f, fw, {"name", "rest_pose"});
      ExternalFrameConfig frame;
      read_opt(f, "name", fw, frame.name);
      if (f["rest_pose"]) frame.rest_pose = read_pose(f["rest_pose"], fw.sub("rest_pose"));
      cfg.frames.push_back(frame);
    }
  }
  if (root["frames_motion"])
    cfg.frames_motion = resolve(root["frames_motion"], top.sub("frames_motion"));

  if (root["garments"]) {
    const auto w = top.sub("garments");
    if (!root["garments"].IsSequence()) w.fail("expected a list of garments");
    for (size_t i = 0; i < root["garments"].size(); ++i) {
      const auto& node = root["garments"][i];
      const auto gw = w.sub(std::to_string(i));
      auto keys = kGarmentKeys;
      keys.insert("file");
      check_keys(node, gw, keys);
      GarmentConfig g;
      if (node["file"]) {
        // A garment file holds the same keys; keys given in the scene override it.
        const auto file = resolve(node["file"], gw.sub("file"));
        const YAML::Node gnode = load_yaml(file);
        const Where fw{file, ""};
        check_keys(gnode, fw, kGarmentKeys);
        read_garment_keys(gnode, fw,
                          Resolver{fs::path(file).parent_path().string(), resolve.packages}, g);
      }
      read_garment_keys(node, gw, resolve, g);
      cfg.garments.push_back(std::move(g));
    }
  }

  if (root["physics"]) {
    const auto& p = root["physics"];
    const auto w = top.sub("physics");
    check_keys(p, w,
               {"thickness", "gravity", "collision_eps", "collision_weight", "friction_mu",
                "friction_radius", "friction_smoothing", "contact_search_radius"});
    auto& ph = cfg.physics;
    read_opt(p, "thickness", w, ph.thickness);
    read_opt(p, "gravity", w, ph.gravity);
    read_opt(p, "collision_eps", w, ph.collision_eps);
    read_opt(p, "collision_weight", w, ph.collision_weight);
    read_opt(p, "friction_mu", w, ph.friction_mu);
    read_opt(p, "friction_radius", w, ph.friction_radius);
    read_opt(p, "friction_smoothing", w, ph.friction_smoothing);
    read_opt(p, "contact_search_radius", w, ph.contact_search_radius);
  }
  if (root["solver"]) {
    const auto& s = root["solver"];
    const auto w = top.sub("solver");
    check_keys(
        s, w,
        {"type", "max_iterations", "relative_tolerance", "absolute_tolerance", "max_line_search",
         "contact_rounds", "weights", "threads", "report_energy", "precision", "refine_iterations",
         "refine_contact_rounds", "line_search", "smoothing_iterations", "lift_out_of_body",
         "strain_limit", "strain_limit_iterations", "max_substeps", "substep_strain"});
    read_opt(s, "type", w, cfg.solver);
    if (s["weights"]) cfg.network.weights = resolve(s["weights"], w.sub("weights"));
    read_opt(s, "threads", w, cfg.network.threads);
    read_opt(s, "report_energy", w, cfg.network.report_energy);
    read_opt(s, "precision", w, cfg.network.precision);
    read_opt(s, "refine_iterations", w, cfg.network.refine_iterations);
    read_opt(s, "refine_contact_rounds", w, cfg.network.refine_contact_rounds);
    read_opt(s, "line_search", w, cfg.network.line_search);
    read_opt(s, "smoothing_iterations", w, cfg.network.smoothing_iterations);
    read_opt(s, "lift_out_of_body", w, cfg.network.lift_out_of_body);
    read_opt(s, "strain_limit", w, cfg.network.strain_limit);
    read_opt(s, "strain_limit_iterations", w, cfg.network.strain_limit_iterations);
    read_opt(s, "max_iterations", w, cfg.newton.max_iterations);
    read_opt(s, "relative_tolerance", w, cfg.newton.relative_tolerance);
    read_opt(s, "absolute_tolerance", w, cfg.newton.absolute_tolerance);
    read_opt(s, "max_line_search", w, cfg.newton.max_line_search);
    read_opt(s, "contact_rounds", w, cfg.newton.contact_rounds);
    read_opt(s, "max_substeps", w, cfg.substeps.max);
    read_opt(s, "substep_strain", w, cfg.substeps.strain);
  }
  if (root["rest"]) {
    const auto& r = root["rest"];
    const auto w = top.sub("rest");
    check_keys(r, w, {"enabled", "still_steps", "body_speed", "garment_speed", "wake_distance"});
    read_opt(r, "enabled", w, cfg.rest.enabled);
    read_opt(r, "still_steps", w, cfg.rest.still_steps);
    read_opt(r, "body_speed", w, cfg.rest.body_speed);
    read_opt(r, "garment_speed", w, cfg.rest.garment_speed);
    read_opt(r, "wake_distance", w, cfg.rest.wake_distance);
  }
  if (root["fallback"]) {
    const auto& f = root["fallback"];
    const auto w = top.sub("fallback");
    check_keys(f, w, {"enabled", "max_edge_strain", "max_penetration"});
    read_opt(f, "enabled", w, cfg.fallback.enabled);
    read_opt(f, "max_edge_strain", w, cfg.fallback.max_edge_strain);
    read_opt(f, "max_penetration", w, cfg.fallback.max_penetration);
  }
  cfg.validate();
  return cfg;
}

// scene_from_yaml with any yaml-cpp error it did not anticipate as a SceneError naming the file.
SceneConfig checked_scene_from_yaml(const YAML::Node& root, const std::string& path) {
  try {
    return scene_from_yaml(root, path);
  } catch (const YAML::Exception& e) {
    throw SceneError(fmt::format("{}: {}", path, e.what()));
  }
}

}  // namespace

SceneConfig SceneConfig::load(const std::string& path) {
  return checked_scene_from_yaml(load_yaml(path), path);
}

SceneConfig SceneConfig::parse(const std::string& text, const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw SceneError(fmt::format("{}: not valid YAML: {}", path, e.what()));
  }
  return checked_scene_from_yaml(root, path);
}

void SceneConfig::validate() const {
  const Where top{path.empty() ? std::string("scene") : path, ""};
  if (!std::isfinite(dt) || dt <= 0 || dt > 1.0)
    top.sub("dt").fail(fmt::format("{} s is not in (0, 1]", dt));
  const auto bw = top.sub("body");
  if (body.type == "urdf") {
    if (body.urdf.empty()) bw.sub("urdf").fail("a urdf body needs 'urdf'");
    if (!fs::exists(body.urdf)) bw.sub("urdf").fail(fmt::format("file not found: {}", body.urdf));
    if (!body.motion.empty() && !fs::exists(body.motion)) {
      bw.sub("motion").fail(fmt::format("file not found: {}", body.motion));
    }
  } else if (body.type == "mesh_sequence") {
    if (body.mesh_pattern.empty())
      bw.sub("mesh_pattern").fail("a mesh_sequence body needs 'mesh_pattern'");
    if (!std::isfinite(body.mesh_fps) || body.mesh_fps <= 0) bw.sub("mesh_fps").fail("must be > 0");
  } else if (body.type != "none") {
    bw.sub("type").fail(fmt::format("'{}' is not one of urdf, mesh_sequence, none", body.type));
  }
  if (garments.empty()) top.sub("garments").fail("a scene needs at least one garment");
  std::set<std::string> names, frame_names;
  for (const auto& f : frames) {
    if (f.name.empty()) top.sub("frames").fail("a frame needs a 'name'");
    if (!frame_names.insert(f.name).second)
      top.sub("frames").fail(fmt::format("frame '{}' given twice", f.name));
  }
  if (!frames_motion.empty() && !fs::exists(frames_motion)) {
    top.sub("frames_motion").fail(fmt::format("file not found: {}", frames_motion));
  }
  for (size_t i = 0; i < garments.size(); ++i) {
    const auto& g = garments[i];
    const auto gw = top.sub(fmt::format("garments.{}", i));
    if (g.name.empty()) gw.sub("name").fail("a garment needs a 'name'");
    if (!names.insert(g.name).second)
      gw.sub("name").fail(fmt::format("garment '{}' given twice", g.name));
    if (g.mesh.empty()) gw.sub("mesh").fail("a garment needs a 'mesh'");
    if (!fs::exists(g.mesh)) gw.sub("mesh").fail(fmt::format("file not found: {}", g.mesh));
    if (!std::isfinite(g.mesh_scale) || g.mesh_scale <= 0) gw.sub("mesh_scale").fail("must be > 0");
    try {
      g.material.validate(fmt::format("{}: garment '{}' material", top.file, g.name));
    } catch (const Error& e) {
      throw SceneError(e.what());
    }
    for (const auto& p : g.pins) {
      if (p.frame.empty()) gw.sub("pins").fail(fmt::format("pin set '{}' needs a 'frame'", p.name));
      if (p.vertices.empty())
        gw.sub("pins").fail(fmt::format("pin set '{}' has no vertices", p.name));
      for (int v : p.vertices) {
        if (v < 0)
          gw.sub("pins").fail(fmt::format("pin set '{}': negative vertex index {}", p.name, v));
      }
    }
  }
  try {
    physics.validate(top.file + ": physics");
    newton.validate(top.file + ": solver");
  } catch (const Error& e) {
    throw SceneError(e.what());
  }
  if (solver != "newton" && solver != "network") {
    top.sub("solver.type").fail(fmt::format("'{}' is not one of newton, network", solver));
  }
  if (network.threads < 0) {
    top.sub("solver.threads")
        .fail(fmt::format("{} is negative (0: one per hardware thread)", network.threads));
  }
  if (network.precision != "float32" && network.precision != "bfloat16") {
    top.sub("solver.precision")
        .fail(fmt::format("'{}' is not one of float32, bfloat16", network.precision));
  }
  if (network.refine_iterations < 0 || network.refine_iterations > 100) {
    top.sub("solver.refine_iterations")
        .fail(fmt::format("{} is not in [0, 100]", network.refine_iterations));
  }
  if (network.smoothing_iterations < 0 || network.smoothing_iterations > 100) {
    top.sub("solver.smoothing_iterations")
        .fail(fmt::format("{} is not in [0, 100]", network.smoothing_iterations));
  }
  if (network.refine_contact_rounds < 0 || network.refine_contact_rounds > 100) {
    top.sub("solver.refine_contact_rounds")
        .fail(fmt::format("{} is not in [0, 100]", network.refine_contact_rounds));
  }
  if (!std::isfinite(network.strain_limit) || network.strain_limit < 0) {
    top.sub("solver.strain_limit")
        .fail(fmt::format("{} is not >= 0 (0: off)", network.strain_limit));
  }
  if (network.strain_limit_iterations < 1 || network.strain_limit_iterations > 1000) {
    top.sub("solver.strain_limit_iterations")
        .fail(fmt::format("{} is not in [1, 1000]", network.strain_limit_iterations));
  }
  if (substeps.max < 1 || substeps.max > 64) {
    top.sub("solver.max_substeps").fail(fmt::format("{} is not in [1, 64]", substeps.max));
  }
  if (!std::isfinite(substeps.strain) || substeps.strain <= 0) {
    top.sub("solver.substep_strain").fail(fmt::format("{} is not > 0", substeps.strain));
  }
  const auto rw = top.sub("rest");
  if (rest.still_steps < 1)
    rw.sub("still_steps").fail(fmt::format("{} is not >= 1", rest.still_steps));
  const std::pair<const char*, double> speeds[] = {{"body_speed", rest.body_speed},
                                                   {"garment_speed", rest.garment_speed},
                                                   {"wake_distance", rest.wake_distance}};
  for (const auto& [key, value] : speeds) {
    if (!std::isfinite(value) || value < 0)
      rw.sub(key).fail(fmt::format("{} m is not >= 0", value));
  }
  const auto fw = top.sub("fallback");
  if (!std::isfinite(fallback.max_edge_strain) || fallback.max_edge_strain <= 0)
    fw.sub("max_edge_strain").fail(fmt::format("{} is not > 0", fallback.max_edge_strain));
  if (!std::isfinite(fallback.max_penetration) || fallback.max_penetration <= 0)
    fw.sub("max_penetration").fail(fmt::format("{} m is not > 0", fallback.max_penetration));
  if (solver == "network") {
    const auto ww = top.sub("solver.weights");
    if (network.weights.empty())
      ww.fail("the network solver needs 'weights' (a .safetensors model: path or package:// URI)");
    if (!fs::is_regular_file(network.weights))
      ww.fail(fmt::format("file not found: {}", network.weights));
  }
}

void override_solver(SceneConfig& config, const std::string& solver, const std::string& weights,
                     const std::string& base_dir, const std::string& where) {
  if (!solver.empty()) {
    if (solver != "newton" && solver != "network") {
      throw SceneError(fmt::format("{}: solver '{}' is not one of newton, network", where, solver));
    }
    config.solver = solver;
  }
  if (!weights.empty()) {
    std::map<std::string, std::string> packages;
    if (!config.package_root.empty()) packages["hood_cloth"] = config.package_root;
    try {
      config.network.weights = ResourceResolver(base_dir, packages).resolve(weights);
    } catch (const Error& e) {
      throw SceneError(fmt::format("{}: {}", where, e.what()));
    }
  }
  if (config.solver == "network" && config.network.weights.empty()) {
    throw SceneError(
        fmt::format("{}: the network solver needs a model (.safetensors), and the scene {} has no "
                    "solver.weights",
                    where, config.path));
  }
  config.validate();
}

std::string NetworkSolverConfig::describe_step_corrections() const {
  std::vector<std::string> parts;
  if (line_search) parts.emplace_back("line search from coasting");
  if (smoothing_iterations > 0) {
    parts.push_back(fmt::format("{} Jacobi-PCG smoothing iteration(s)", smoothing_iterations));
  }
  if (strain_limit > 0) {
    parts.push_back(fmt::format("edges stretched past {:g}% shortened to it", 100 * strain_limit));
  }
  if (lift_out_of_body) parts.emplace_back("free vertices inside the body lifted out");
  if (refine_iterations > 0) {
    parts.push_back(fmt::format(
        "{} Newton iteration(s) from its step{}", refine_iterations,
        refine_contact_rounds > 0
            ? fmt::format(" (contacts refreshed, {} round(s) at most)", refine_contact_rounds)
            : ""));
  }
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : ", ") + p;
  return out;
}

}  // namespace hood_cloth
