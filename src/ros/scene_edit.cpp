#include "hood_cloth/ros/scene_edit.h"

#include <fmt/format.h>

#include <algorithm>

namespace hood_cloth {
namespace {

void check_garment(const SceneModel& model, int garment, const char* what) {
  if (garment < 0 || garment >= static_cast<int>(model.garments.size())) {
    throw Error(fmt::format("{}: garment index {} out of range ({} garments)", what, garment,
                            model.garments.size()));
  }
}

// The cloth model of `g` rebuilt with `material` and the union of the vertices of `pins`.
ClothModel rebuild_cloth(const GarmentModel& g, const Material& material,
                         const std::vector<PinSet>& pins) {
  std::vector<int> pinned;
  for (const auto& p : pins) pinned.insert(pinned.end(), p.vertices.begin(), p.vertices.end());
  std::sort(pinned.begin(), pinned.end());
  pinned.erase(std::unique(pinned.begin(), pinned.end()), pinned.end());
  TriMesh rest{g.cloth.rest, g.cloth.faces};
  return ClothModel::build(rest, material, std::move(pinned), g.name);
}

}  // namespace

SceneModel build_scene_model(const SceneConfig& config, BodyModel body) {
  if (config.body.type != "urdf") {
    throw SceneError(fmt::format("{}: body.type is '{}', but a URDF body was given", config.path,
                                 config.body.type));
  }
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size()));
  const std::vector<Isometry> link_rest = body.link_poses(q0, config.body.rest_root);
  // Build the garments as for a body-less scene whose frames are the body's links (at their rest
  // poses) followed by the scene's frames: pins on links then resolve exactly as build() does.
  SceneConfig flat = config;
  flat.body.type = "none";
  flat.frames.clear();
  for (size_t l = 0; l < link_rest.size(); ++l) {
    const auto& name = body.link_names()[l];
    for (const auto& f : config.frames) {
      if (f.name == name) {
        throw SceneError(fmt::format("{}: frame '{}' is also a link of the body '{}'", config.path,
                                     name, body.name()));
      }
    }
    flat.frames.push_back({name, link_rest[l]});
  }
  flat.frames.insert(flat.frames.end(), config.frames.begin(), config.frames.end());
  SceneModel model = SceneModel::build(flat);
  model.config = config;
  model.body_faces = body.faces();
  body.pose(q0, config.body.rest_root, model.body_rest);
  model.num_body_links = static_cast<int>(body.link_names().size());
  model.body = std::move(body);
  return model;
}

void set_body_mesh(SceneModel& model, const Triangles& faces, const Points& rest) {
  if (model.body) throw Error("set_body_mesh: the scene's body is a URDF body");
  if (faces.rows() == 0) throw Error("set_body_mesh: the body mesh has no triangles");
  if (faces.minCoeff() < 0 || faces.maxCoeff() >= rest.rows()) {
    throw Error(
        fmt::format("set_body_mesh: triangle index out of range ({} vertices)", rest.rows()));
  }
  if (!rest.allFinite()) throw Error("set_body_mesh: non-finite body vertex");
  model.body_faces = faces;
  model.body_rest = rest;
}

int garment_index(const SceneModel& model, const std::string& name) {
  for (size_t g = 0; g < model.garments.size(); ++g) {
    if (model.garments[g].name == name) return static_cast<int>(g);
  }
  return -1;
}

int add_external_frame(SceneModel& model, const std::string& name, const Isometry& rest_pose) {
  if (name.empty()) throw Error("add_external_frame: empty frame name");
  if (const int existing = model.frame_index(name); existing >= 0) return existing;
  model.config.frames.push_back({name, rest_pose});
  model.frame_names.push_back(name);
  return static_cast<int>(model.frame_names.size()) - 1;
}

void attach_pin_set(SceneModel& model, int garment, PinSet pin) {
  check_garment(model, garment, "attach_pin_set");
  auto& g = model.garments[static_cast<size_t>(garment)];
  const auto fail = [&](const std::string& reason) {
    throw Error(fmt::format("garment '{}' pin set '{}': {}", g.name, pin.name, reason));
  };
  if (pin.name.empty()) fail("a pin set needs a name");
  for (const auto& p : g.pins) {
    if (p.name == pin.name) fail("a pin set of that name exists");
  }
  if (pin.frame < 0 || pin.frame >= static_cast<int>(model.frame_names.size())) {
    fail(fmt::format("frame index {} out of range ({} frames)", pin.frame,
                     model.frame_names.size()));
  }
  if (pin.vertices.empty()) fail("no vertices");
  if (pin.local.rows() != static_cast<Eigen::Index>(pin.vertices.size())) {
    fail(fmt::format("{} offsets for {} vertices", pin.local.rows(), pin.vertices.size()));
  }
  for (int v : pin.vertices) {
    if (v < 0 || v >= g.cloth.num_vertices()) {
      fail(fmt::format("vertex {} out of range ({} vertices)", v, g.cloth.num_vertices()));
    }
  }
  std::vector<PinSet> pins = g.pins;
  pins.push_back(pin);
  ClothModel cloth = rebuild_cloth(g, g.cloth.material, pins);
  auto& gc = model.config.garments[static_cast<size_t>(garment)];
  gc.pins.push_back({pin.name, model.frame_names[static_cast<size_t>(pin.frame)], pin.vertices,
                     pin.outside_body});
  g.pins = std::move(pins);
  g.cloth = std::move(cloth);
  build_garment_graph(model, garment);  // the network sees the new pinned vertices
}

void detach_pin_set(SceneModel& model, int garment, const std::string& name) {
  check_garment(model, garment, "detach_pin_set");
  auto& g = model.garments[static_cast<size_t>(garment)];
  std::vector<PinSet> pins = g.pins;
  const auto it =
      std::find_if(pins.begin(), pins.end(), [&](const PinSet& p) { return p.name == name; });
  if (it == pins.end()) {
    std::string names;
    for (const auto& p : g.pins) names += (names.empty() ? "" : ", ") + p.name;
    throw Error(fmt::format("garment '{}' has no pin set '{}' (it has: {})", g.name, name,
                            names.empty() ? "none" : names));
  }
  pins.erase(it);
  ClothModel cloth = rebuild_cloth(g, g.cloth.material, pins);
  auto& config_pins = model.config.garments[static_cast<size_t>(garment)].pins;
  config_pins.erase(std::remove_if(config_pins.begin(), config_pins.end(),
                                   [&](const PinSetConfig& p) { return p.name == name; }),
                    config_pins.end());
  g.pins = std::move(pins);
  g.cloth = std::move(cloth);
  build_garment_graph(model, garment);
}

void set_garment_material(SceneModel& model, int garment, const Material& material) {
  check_garment(model, garment, "set_garment_material");
  auto& g = model.garments[static_cast<size_t>(garment)];
  material.validate(fmt::format("garment '{}' material", g.name));
  ClothModel cloth = rebuild_cloth(g, material, g.pins);
  model.config.garments[static_cast<size_t>(garment)].material = material;
  g.cloth = std::move(cloth);
}

}  // namespace hood_cloth
