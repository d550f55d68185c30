#include "hood_cloth/sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth {
namespace fs = std::filesystem;

SceneModel SceneModel::build(const SceneConfig& config) {
  SceneModel model;
  model.config = config;
  const auto& bc = config.body;
  if (bc.type == "urdf") {
    BodyLoadOptions options;
    options.prefer_collision = bc.prefer_collision;
    if (!config.package_root.empty()) options.package_paths["hood_cloth"] = config.package_root;
    model.body = BodyModel::from_urdf_file(bc.urdf, options);
    model.body_faces = model.body->faces();
    model.body->pose(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.body->joints().size())),
                     bc.rest_root, model.body_rest);
    model.frame_names = model.body->link_names();
  } else if (bc.type == "mesh_sequence") {
    MeshLoadOptions options;
    model.body_sequence = BodyMeshSequence::from_files(bc.mesh_pattern, bc.mesh_fps, options);
    model.body_faces = model.body_sequence->faces;
    model.body_rest = model.body_sequence->frames.front();
  }
  model.num_body_links = static_cast<int>(model.frame_names.size());
  for (const auto& f : config.frames) model.frame_names.push_back(f.name);

  const BodyFrame rest = rest_frame(model);
  for (const auto& gc : config.garments) {
    MeshLoadOptions options;
    options.scale = gc.mesh_scale;
    TriMesh mesh = load_mesh(gc.mesh, options);
    GarmentModel garment;
    garment.name = gc.name;
    std::vector<int> pinned;
    for (const auto& pc : gc.pins) {
      PinSet pin;
      pin.name = pc.name;
      pin.frame = model.frame_index(pc.frame);
      if (pin.frame < 0) {
        throw SceneError(
            fmt::format("{}: garment '{}' pin set '{}': frame '{}' is neither a body "
                        "link nor a scene frame",
                        config.path, gc.name, pc.name, pc.frame));
      }
      pin.vertices = pc.vertices;
      pin.local.resize(static_cast<Eigen::Index>(pin.vertices.size()), 3);
      const Isometry inv = rest.frames[static_cast<size_t>(pin.frame)].inverse();
      for (size_t i = 0; i < pin.vertices.size(); ++i) {
        const int v = pin.vertices[i];
        if (v >= mesh.num_vertices()) {
          throw SceneError(
              fmt::format("{}: garment '{}' pin set '{}': vertex {} out of range ({} "
                          "vertices in {})",
                          config.path, gc.name, pc.name, v, mesh.num_vertices(), gc.mesh));
        }
        pin.local.row(static_cast<Eigen::Index>(i)) =
            (inv * Vec3(mesh.vertices.row(v).transpose())).transpose();
        pinned.push_back(v);
      }
      garment.pins.push_back(std::move(pin));
    }
    std::sort(pinned.begin(), pinned.end());
    pinned.erase(std::unique(pinned.begin(), pinned.end()), pinned.end());
    garment.cloth = ClothModel::build(mesh, gc.material, pinned);
    model.garments.push_back(std::move(garment));
  }
  return model;
}

int SceneModel::frame_index(const std::string& name) const {
  const auto it = std::find(frame_names.begin(), frame_names.end(), name);
  return it == frame_names.end() ? -1 : static_cast<int>(it - frame_names.begin());
}

BodyFrame rest_frame(const SceneModel& model) {
  BodyFrame frame;
  frame.body = model.body_rest;
  if (model.body) {
    frame.frames = model.body->link_poses(
        Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.body->joints().size())),
        model.config.body.rest_root);
  }
  for (const auto& f : model.config.frames) frame.frames.push_back(f.rest_pose);
  return frame;
}

void pose_body_frame(const SceneModel& model, const Eigen::VectorXd& q, const Isometry& root,
                     const std::vector<Isometry>& external, double time, BodyFrame& out) {
  out.time = time;
  out.frames.clear();
  if (model.body) {
    model.body->pose(q, root, out.body);
    out.frames = model.body->link_poses(q, root);
  }
  const auto& frames = model.config.frames;
  if (!external.empty() && external.size() != frames.size()) {
    throw Error(fmt::format("pose_body_frame: {} external frame poses for {} scene frames",
                            external.size(), frames.size()));
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    out.frames.push_back(external.empty() ? frames[i].rest_pose : external[i]);
  }
}

Simulator::Simulator(const SceneModel& model) : model_(model) {
  work_.resize(model.garments.size());
  for (size_t g = 0; g < model.garments.size(); ++g) {
    work_[g].potential =
        std::make_unique<IncrementalPotential>(model.garments[g].cloth, model.config.physics);
    work_[g].solver = NewtonSolver(model.config.newton);
  }
}

void Simulator::reset(SceneState& state) const {
  state = SceneState();
  state.body = rest_frame(model_);
  for (const auto& g : model_.garments) {
    state.x_prev.push_back(g.cloth.rest);
    state.x_curr.push_back(g.cloth.rest);
  }
  state.last_reports.resize(model_.garments.size());
}

void Simulator::step(SceneState& state, const BodyFrame& next) {
  if (next.frames.size() != model_.frame_names.size()) {
    throw Error(fmt::format("Simulator::step: body frame has {} frame poses, scene has {}",
                            next.frames.size(), model_.frame_names.size()));
  }
  const bool has_body = model_.body_faces.rows() > 0;
  if (has_body) {
    if (next.body.rows() != model_.body_rest.rows() || state.body.body.rows() != next.body.rows()) {
      throw Error(
          fmt::format("Simulator::step: body frame has {} vertices, the scene's body has {}",
                      next.body.rows(), model_.body_rest.rows()));
    }
    if (!bvh_built_) {
      bvh_curr_ = TriangleBVH(state.body.body, model_.body_faces);
      bvh_next_ = TriangleBVH(next.body, model_.body_faces);
      bvh_built_ = true;
    } else {
      bvh_next_.refit(next.body);
    }
  }
  const double dt = model_.config.dt;
  for (size_t g = 0; g < model_.garments.size(); ++g) {
    const auto& garment = model_.garments[g];
    auto& w = work_[g];
    const Points& x_prev = state.x_prev[g];
    const Points& x_curr = state.x_curr[g];
    w.pin_targets = x_curr;
    for (const auto& pin : garment.pins) {
      const Isometry& frame = next.frames[static_cast<size_t>(pin.frame)];
      for (size_t i = 0; i < pin.vertices.size(); ++i) {
        w.pin_targets.row(pin.vertices[i]) =
            (frame * Vec3(pin.local.row(static_cast<Eigen::Index>(i)).transpose())).transpose();
      }
    }
    StepInputs inputs;
    inputs.x_prev = &x_prev;
    inputs.x_curr = &x_curr;
    inputs.pin_targets = &w.pin_targets;
    inputs.dt = dt;
    if (has_body) {
      inputs.body.at_t = &state.body.body;
      inputs.body.at_next = &next.body;
      inputs.body.faces = &model_.body_faces;
      inputs.body.bvh_at_t = &bvh_curr_;
    }
    w.potential->prepare(inputs);
    w.x_next = 2.0 * x_curr - x_prev;  // coasting: the natural first guess of an implicit step
    auto& report = state.last_reports[g];
    report.newton = w.solver.solve(*w.potential, inputs, w.x_next);
    report.finite = w.x_next.allFinite();
    report.max_edge_strain = max_edge_strain(garment.cloth, w.x_next);
    report.max_penetration =
        has_body ? max_penetration(w.x_next, bvh_next_, model_.config.physics.contact_search_radius)
                 : 0.0;
    state.x_prev[g].swap(state.x_curr[g]);
    state.x_curr[g].swap(w.x_next);
  }
  if (has_body) std::swap(bvh_curr_, bvh_next_);
  state.body = next;
  state.time = next.time;
  ++state.frame;
}

double max_edge_strain(const ClothModel& cloth, const Points& x) {
  double worst = 0;
  for (const auto& e : cloth.topology.edges) {
    const double rest = (cloth.rest.row(e.v0) - cloth.rest.row(e.v1)).norm();
    const double now = (x.row(e.v0) - x.row(e.v1)).norm();
    if (rest > 0) worst = std::max(worst, std::abs(now / rest - 1.0));
  }
  return worst;
}

double max_penetration(const Points& x, const TriangleBVH& body_bvh, double search_radius) {
  double deepest = 0;
  for (Eigen::Index v = 0; v < x.rows(); ++v) {
    const Vec3 p = x.row(v).transpose();
    const NearestFace nf = body_bvh.nearest(p, search_radius);
    if (nf.face < 0) continue;
    const double d = face_normal(body_bvh.vertices(), body_bvh.faces(), nf.face).dot(p - nf.point);
    deepest = std::max(deepest, -d);
  }
  return deepest;
}

}  // namespace hood_cloth
