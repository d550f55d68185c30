#include "hood_cloth/sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/model/engine.h"
#include "hood_cloth/physics/strain_limit.h"

namespace hood_cloth {
namespace fs = std::filesystem;
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// The smoother of the network's steps (at least one iteration, so that it always constructs).
JacobiPcgOptions smoothing_options(const NetworkSolverConfig& network) {
  JacobiPcgOptions o;
  o.iterations = std::max(1, network.smoothing_iterations);
  return o;
}

}  // namespace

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
      pin.outside_body = pc.outside_body;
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

  if (config.solver == "network") {
    const std::string where = fmt::format("{}: solver.weights", config.path);
    try {
      model.network = std::make_shared<const ModelData>(load_model(config.network.weights));
    } catch (const Error& e) {
      throw SceneError(fmt::format("{}: {}", where, e.what()));
    }
    if (!model.network->normalizers.frozen()) {
      throw SceneError(fmt::format(
          "{}: {}: the feature normalisers are not frozen (a model saved during the training "
          "warm-up cannot be run)",
          where, config.network.weights));
    }
    for (size_t g = 0; g < model.garments.size(); ++g) {
      build_garment_graph(model, static_cast<int>(g));
    }
  }
  return model;
}

void build_garment_graph(SceneModel& model, int garment) {
  if (garment < 0 || garment >= static_cast<int>(model.garments.size())) {
    throw Error(fmt::format("build_garment_graph: garment index {} out of range ({} garments)",
                            garment, model.garments.size()));
  }
  if (!model.network) return;
  auto& g = model.garments[static_cast<size_t>(garment)];
  const NetworkConfig& net = model.network->config;
  try {
    g.graph = GarmentGraph::build(TriMesh{g.cloth.rest, g.cloth.faces}, g.cloth.pinned,
                                  net.num_coarse_levels, g.name);
  } catch (const Error& e) {
    throw SceneError(fmt::format("{}: garment '{}': the network's graph: {}", model.config.path,
                                 g.name, e.what()));
  }
  if (g.graph.hierarchy.num_levels() < net.num_levels()) {
    throw SceneError(fmt::format(
        "{}: garment '{}': its graph has {} hierarchy levels, the network ({}) needs {}",
        model.config.path, g.name, g.graph.hierarchy.num_levels(), model.config.network.weights,
        net.num_levels()));
  }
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

void interpolate_body_frame(const SceneModel& model, const BodyFrame& a, const BodyFrame& b,
                            double s, BodyFrame& out) {
  if (a.frames.size() != b.frames.size() || a.body.rows() != b.body.rows()) {
    throw Error(
        fmt::format("interpolate_body_frame: frames of {} and {} poses, {} and {} body "
                    "vertices",
                    a.frames.size(), b.frames.size(), a.body.rows(), b.body.rows()));
  }
  out.time = (1 - s) * a.time + s * b.time;
  out.frames.resize(a.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    const Eigen::Quaterniond qa(a.frames[i].rotation()), qb(b.frames[i].rotation());
    Isometry pose = Isometry::Identity();
    pose.linear() = qa.slerp(s, qb).toRotationMatrix();
    pose.translation() = (1 - s) * a.frames[i].translation() + s * b.frames[i].translation();
    out.frames[i] = pose;
  }
  out.body.resize(b.body.rows(), 3);
  const std::vector<int>* vertex_link = model.body ? &model.body->vertex_link() : nullptr;
  const auto links = static_cast<size_t>(model.num_body_links);
  // A link's vertices are consecutive: its motion from b to s is computed once per run of them.
  int moved_link = -1;
  Isometry b_to_s = Isometry::Identity();
  for (Eigen::Index v = 0; v < b.body.rows(); ++v) {
    const int link = vertex_link != nullptr && static_cast<size_t>(v) < vertex_link->size()
                         ? (*vertex_link)[static_cast<size_t>(v)]
                         : -1;
    if (link >= 0 && static_cast<size_t>(link) < links) {
      // Rigid in its link: the vertex at b carried by the link's motion from b to s.
      if (link != moved_link) {
        const auto l = static_cast<size_t>(link);
        b_to_s = out.frames[l] * b.frames[l].inverse();
        moved_link = link;
      }
      out.body.row(v) = (b_to_s * Vec3(b.body.row(v).transpose())).transpose();
    } else {
      out.body.row(v) = (1 - s) * a.body.row(v) + s * b.body.row(v);
    }
  }
}

Simulator::Simulator(const SceneModel& model) : model_(model) {
  work_.resize(model.garments.size());
  for (size_t g = 0; g < model.garments.size(); ++g) {
    work_[g].potential =
        std::make_unique<IncrementalPotential>(model.garments[g].cloth, model.config.physics);
    work_[g].solver = NewtonSolver(model.config.newton);
    NewtonOptions refine = model.config.newton;
    refine.max_iterations = std::max(1, model.config.network.refine_iterations);
    refine.contact_rounds = model.config.network.refine_contact_rounds;
    work_[g].refine = NewtonSolver(refine);
    work_[g].smoother = JacobiPcg(smoothing_options(model.config.network));
  }
  if (model.config.solver == "network") {
    const std::string where = fmt::format("{}: solver.weights", model.config.path);
    if (!model.network) {
      throw SceneError(
          fmt::format("{}: the network solver needs the model read by SceneModel::build", where));
    }
    EngineOptions options;
    options.threads = model.config.network.threads;
    options.bf16 = model.config.network.precision == "bfloat16";
    try {
      engine_ = std::make_unique<InferenceEngine>(*model.network, options);
    } catch (const Error& e) {
      throw SceneError(fmt::format("{}: {}: {}", where, model.config.network.weights, e.what()));
    }
    net_inputs_.reserve(model.garments.size());
    net_out_.resize(model.garments.size());
  }
}

Simulator::~Simulator() = default;

void Simulator::reset(SceneState& state) const {
  state = SceneState();
  state.body = rest_frame(model_);
  state.body_prev = state.body.body;
  for (const auto& g : model_.garments) {
    state.x_prev.push_back(g.cloth.rest);
    state.x_curr.push_back(g.cloth.rest);
  }
  state.last_reports.resize(model_.garments.size());
  state.still_steps.assign(model_.garments.size(), 0);
  state.fallback_steps.assign(model_.garments.size(), 0);
  state.body_drift.assign(model_.garments.size(), 0.0);
}

bool Simulator::inputs_still(const SceneState& state, const BodyFrame& next, int garment,
                             double* body_move) const {
  const RestConfig& rest = model_.config.rest;
  const double limit2 = rest.body_speed * rest.body_speed;
  const Points& x = state.x_curr[garment];
  for (int v : model_.garments[garment].cloth.pinned) {
    if ((work_[garment].pin_targets.row(v) - x.row(v)).squaredNorm() >= limit2) return false;
  }
  if (model_.body_faces.rows() == 0) return true;
  const Eigen::RowVector3d lo = x.colwise().minCoeff().array() - rest.wake_distance;
  const Eigen::RowVector3d hi = x.colwise().maxCoeff().array() + rest.wake_distance;
  const Points& body = state.body.body;
  double fastest2 = 0;
  for (Eigen::Index b = 0; b < body.rows(); ++b) {
    const auto p = body.row(b);
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
    fastest2 = std::max(fastest2, (next.body.row(b) - p).squaredNorm());
  }
  *body_move = std::sqrt(fastest2);
  return fastest2 < limit2;
}

void Simulator::set_pin_targets(size_t garment, const Points& x_curr,
                                const std::vector<Isometry>& frames, const TriangleBVH* body_bvh,
                                Points& targets, GarmentStepReport* report) const {
  const PhysicsParams& physics = model_.config.physics;
  targets = x_curr;
  if (report != nullptr) {
    report->pins_lifted = 0;
    report->max_pin_lift = 0;
  }
  for (const auto& pin : model_.garments[garment].pins) {
    const Isometry& frame = frames[static_cast<size_t>(pin.frame)];
    for (size_t i = 0; i < pin.vertices.size(); ++i) {
      Vec3 target = frame * Vec3(pin.local.row(static_cast<Eigen::Index>(i)).transpose());
      if (body_bvh != nullptr && pin.outside_body) {
        const double lift = lift_out_of_body(target, *body_bvh, physics.contact_search_radius,
                                             physics.collision_eps);
        if (lift > 0 && report != nullptr) {
          ++report->pins_lifted;
          report->max_pin_lift = std::max(report->max_pin_lift, lift);
        }
      }
      targets.row(pin.vertices[i]) = target.transpose();
    }
  }
}

double Simulator::solve_in_substeps(const SceneState& state, const BodyFrame& next, size_t g, int n,
                                    NewtonReport* report) {
  auto& w = work_[g];
  const ClothModel& cloth = model_.garments[g].cloth;
  const bool has_body = model_.body_faces.rows() > 0;
  const Points& x_curr = state.x_curr[g];
  // The same velocity over a substep of dt / n.
  w.sub_prev = x_curr - (x_curr - state.x_prev[g]) / n;
  w.x_next = x_curr;
  sub_from_ = state.body;
  if (has_body && !sub_bvh_built_) {
    sub_bvh_from_ = bvh_curr_;
    sub_bvh_to_ = bvh_curr_;
    sub_bvh_built_ = true;
  }
  StepInputs inputs;
  inputs.x_prev = &w.sub_prev;
  inputs.x_curr = &w.sub_curr;
  inputs.pin_targets = &w.sub_pins;
  inputs.dt = model_.config.dt / n;
  if (has_body) {
    inputs.body.at_t = &sub_from_.body;
    inputs.body.at_next = &sub_to_.body;
    inputs.body.faces = &model_.body_faces;
    inputs.body.bvh_at_t = &sub_bvh_from_;
  }
  NewtonReport earlier;
  bool converged = true;
  double worst_growth = 0;
  for (int k = 1; k <= n; ++k) {
    if (k < n) {
      interpolate_body_frame(model_, state.body, next, static_cast<double>(k) / n, sub_to_);
    } else {
      sub_to_ = next;
    }
    if (has_body) {
      sub_bvh_from_.refit(sub_from_.body);
      sub_bvh_to_.refit(sub_to_.body);
    }
    w.sub_curr.swap(w.x_next);  // x_next holds the last substep's end
    set_pin_targets(g, w.sub_curr, sub_to_.frames, has_body ? &sub_bvh_to_ : nullptr, w.sub_pins,
                    nullptr);
    w.potential->prepare(inputs);
    w.x_next = 2.0 * w.sub_curr - w.sub_prev;
    NewtonReport r = solve_with_contact_refresh(w.solver, *w.potential, inputs,
                                                has_body ? &sub_bvh_to_ : nullptr, w.x_next);
    worst_growth = std::max(worst_growth, max_stretch_growth(cloth, w.sub_curr, w.x_next));
    converged = converged && r.converged;
    if (k < n) {
      earlier.add_counts(r);
      w.sub_prev.swap(w.sub_curr);
      std::swap(sub_from_, sub_to_);
    } else {
      r.add_counts(earlier);
      r.converged = converged;
      *report = r;
    }
  }
  // Leaves x_next at t+1 and sub_prev at the start of the last substep.
  w.sub_prev.swap(w.sub_curr);
  return worst_growth;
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
  const size_t num_garments = model_.garments.size();
  if (state.still_steps.size() != num_garments) state.still_steps.assign(num_garments, 0);
  if (state.fallback_steps.size() != num_garments) state.fallback_steps.assign(num_garments, 0);
  if (state.body_drift.size() != num_garments) state.body_drift.assign(num_garments, 0.0);
  awake_.assign(num_garments, 1);
  prepared_.assign(num_garments, 0);
  // Pin targets at t+1 and the potential of every awake garment: Newton minimises it, the
  // network's prediction is measured with it (unless network.report_energy is off: then it is
  // prepared only when the fallback needs Newton's step).
  const bool prepare_all = !engine_ || model_.config.network.report_energy ||
                           model_.config.network.refine_iterations > 0 ||
                           model_.config.network.line_search ||
                           model_.config.network.smoothing_iterations > 0;
  for (size_t g = 0; g < num_garments; ++g) {
    const auto& garment = model_.garments[g];
    auto& w = work_[g];
    const Points& x_curr = state.x_curr[g];
    set_pin_targets(g, x_curr, next.frames, has_body ? &bvh_next_ : nullptr, w.pin_targets,
                    &state.last_reports[g]);
    state.last_reports[g].substeps = 1;
    const RestConfig& rest = model_.config.rest;
    if (rest.enabled) {
      // Still means the inputs and the garment itself, for still_steps steps in a row: a
      // swinging garment is slow only for a moment at each turning point.
      int& still = state.still_steps[g];
      double body_move = 0;
      bool slow = inputs_still(state, next, static_cast<int>(g), &body_move);
      if (still >= rest.still_steps) {
        // Asleep: a body creeping slower than body_speed per step must not sink into the held
        // garment unnoticed, so its motion adds up (pins are compared with the held state).
        state.body_drift[g] += body_move;
        slow = slow && state.body_drift[g] < rest.body_speed;
      }
      const double limit2 = rest.garment_speed * rest.garment_speed;
      for (Eigen::Index v = 0; slow && v < x_curr.rows(); ++v) {
        slow = garment.cloth.is_pinned(static_cast<int>(v)) ||
               (x_curr.row(v) - state.x_prev[g].row(v)).squaredNorm() < limit2;
      }
      still = slow ? still + 1 : 0;
      if (!slow) state.body_drift[g] = 0.0;
      awake_[g] = still < rest.still_steps;
    }
    state.last_reports[g].asleep = !awake_[g];
    if (!awake_[g]) continue;
    StepInputs& inputs = w.inputs;
    inputs = StepInputs();
    inputs.x_prev = &state.x_prev[g];
    inputs.x_curr = &x_curr;
    inputs.pin_targets = &w.pin_targets;
    inputs.dt = dt;
    if (has_body) {
      inputs.body.at_t = &state.body.body;
      inputs.body.at_next = &next.body;
      inputs.body.faces = &model_.body_faces;
      inputs.body.bvh_at_t = &bvh_curr_;
    }
    if (prepare_all) {
      w.potential->prepare(inputs);
      prepared_[g] = 1;
    }
  }
  if (engine_) {
    predict_network(state, next, has_body);
  } else {
    for (size_t g = 0; g < num_garments; ++g) {
      if (!awake_[g]) continue;
      auto& w = work_[g];
      GarmentStepReport& report = state.last_reports[g];
      // Coasting: the natural first guess of an implicit step.
      w.x_next = 2.0 * state.x_curr[g] - state.x_prev[g];
      report.newton = solve_with_contact_refresh(w.solver, *w.potential, w.inputs,
                                                 has_body ? &bvh_next_ : nullptr, w.x_next);
      report.energy_reported = true;
      const SubstepConfig& sub = model_.config.substeps;
      if (sub.max > 1 &&
          max_stretch_growth(model_.garments[g].cloth, state.x_curr[g], w.x_next) > sub.strain) {
        // Too fast a change for one implicit step: the same step again in finer substeps.
        NewtonReport work = report.newton;
        for (int n = std::min(2, sub.max);; n = std::min(2 * n, sub.max)) {
          NewtonReport attempt;
          const double growth = solve_in_substeps(state, next, g, n, &attempt);
          report.substeps = n;
          if (growth <= sub.strain || n >= sub.max) {
            attempt.add_counts(work);
            report.newton = attempt;
            break;
          }
          work.add_counts(attempt);
        }
      }
    }
  }
  for (size_t g = 0; g < num_garments; ++g) {
    const auto& garment = model_.garments[g];
    auto& w = work_[g];
    auto& report = state.last_reports[g];
    if (!awake_[g]) {
      // Held: x_{t+1} = x_t, so the next step starts at zero velocity.
      state.x_prev[g] = state.x_curr[g];
      continue;
    }
    const auto measure = [&] {
      report.finite = w.x_next.allFinite();
      const EdgeStrain strain =
          report.finite ? edge_strain(garment.cloth, w.x_next) : EdgeStrain{kInf, kInf};
      report.max_edge_strain = strain.max();
      report.max_edge_stretch = strain.stretch;
      report.max_edge_compression = strain.compression;
      report.stretch_edge = strain.stretch_edge;
      report.compression_edge = strain.compression_edge;
      Penetration deepest{report.finite ? 0.0 : kInf, -1}, deepest_free = deepest;
      if (has_body && report.finite) {
        deepest =
            deepest_penetration(w.x_next, bvh_next_, model_.config.physics.contact_search_radius,
                                &garment.cloth, &deepest_free);
      }
      report.max_penetration = deepest.depth;
      report.max_free_penetration = deepest_free.depth;
      report.deepest_vertex = deepest.vertex;
      report.inside_vertices = deepest.inside;
    };
    measure();
    report.fallback = false;
    report.fallback_reason = "";
    const FallbackConfig& guard = model_.config.fallback;
    if (engine_ && guard.enabled) {
      const char* reason = !report.finite                                        ? "non-finite"
                           : report.max_edge_strain > guard.max_edge_strain      ? "edge strain"
                           : report.max_free_penetration > guard.max_penetration ? "penetration"
                                                                                 : nullptr;
      if (reason != nullptr) {
        // Newton's step of the same state (the potential is prepared) instead of garbage.
        report.fallback = true;
        report.fallback_reason = reason;
        ++state.fallback_steps[g];
        if (!prepared_[g]) {
          w.potential->prepare(w.inputs);
          prepared_[g] = 1;
        }
        w.x_next = 2.0 * state.x_curr[g] - state.x_prev[g];
        report.newton = solve_with_contact_refresh(w.solver, *w.potential, w.inputs,
                                                   has_body ? &bvh_next_ : nullptr, w.x_next);
        report.energy_reported = true;
        measure();
        if (!report.finite) {
          w.x_next = state.x_curr[g];
          measure();
        }
      }
    }
    if (report.substeps > 1 && !report.fallback) {
      // The last substep's velocity, as the x_{t-1} that gives it over a whole step.
      const double n = report.substeps;
      state.x_prev[g] = w.x_next - n * (w.x_next - w.sub_prev);
    } else {
      state.x_prev[g].swap(state.x_curr[g]);
    }
    state.x_curr[g].swap(w.x_next);
  }
  if (has_body) std::swap(bvh_curr_, bvh_next_);
  state.body_prev = state.body.body;  // same size after the first step: no allocation
  state.body = next;
  state.time = next.time;
  ++state.frame;
}

void Simulator::predict_network(SceneState& state, const BodyFrame& next, bool has_body) {
  const auto start = std::chrono::steady_clock::now();
  const NetworkConfig& net = engine_->config();
  if (has_body) {
    // The body at t: area-weighted vertex normals and the point grid of the body edges.
    vertex_normals(state.body.body, model_.body_faces, body_normals_);
    if (!grid_built_ || body_grid_.num_points() != state.body.body.rows()) {
      body_grid_ = PointGrid(state.body.body, net.body_edge_radius);
      grid_built_ = true;
    } else {
      body_grid_.update(state.body.body);
    }
  }
  // A state from before body_prev existed (or of another body size): the body at rest in time.
  const bool has_prev = state.body_prev.rows() == state.body.body.rows();
  net_inputs_.clear();  // keeps its capacity
  for (size_t g = 0; g < model_.garments.size(); ++g) {
    if (!awake_[g]) continue;
    const auto& garment = model_.garments[g];
    GarmentStepInput& in = net_inputs_.emplace_back();
    in = GarmentStepInput();
    in.graph = &garment.graph;
    in.x_prev = &state.x_prev[g];
    in.x_curr = &state.x_curr[g];
    in.pin_targets = &work_[g].pin_targets;
    in.mass = &garment.cloth.mass;
    in.material = garment.cloth.material;
    in.dt = model_.config.dt;
    if (has_body) {
      in.body_prev = has_prev ? &state.body_prev : &state.body.body;
      in.body_curr = &state.body.body;
      in.body_next = &next.body;
      in.body_normals = &body_normals_;
      in.body_grid = &body_grid_;
    }
  }
  if (net_inputs_.empty()) return;
  engine_->predict(net_inputs_, &net_out_);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  size_t k = 0;
  for (size_t g = 0; g < model_.garments.size(); ++g) {
    if (!awake_[g]) continue;
    auto& w = work_[g];
    w.x_next = net_out_[k++];  // same size after the first step: no allocation
    NewtonReport& r = state.last_reports[g].newton;
    r = NewtonReport();
    r.seconds = seconds;
    r.converged = true;
    GarmentStepReport& report = state.last_reports[g];
    report.energy_reported = prepared_[g] != 0;
    report.free_lifted = 0;
    report.max_free_lift = 0;
    report.strain_limited_edges = 0;
    report.stretch_before_limit = 0;
    if (!w.x_next.allFinite()) continue;  // reported by step()
    if (prepared_[g] && model_.config.network.line_search) {
      const auto search_start = std::chrono::steady_clock::now();
      w.coasting = 2.0 * state.x_curr[g] - state.x_prev[g];
      w.potential->apply_pins(w.coasting);
      segment_search_.run(*w.potential, w.coasting, &w.x_next);
      r.seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - search_start).count();
    }
    if (prepared_[g] && model_.config.network.smoothing_iterations > 0) {
      const auto smoothing_start = std::chrono::steady_clock::now();
      w.smoother.run(*w.potential, model_.garments[g].graph.jacobi_coefficients, &w.x_next);
      r.seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - smoothing_start).count();
    }
    const auto corrections_start = std::chrono::steady_clock::now();
    correct_network_step(model_.garments[g].cloth, model_.config.network, model_.config.physics,
                         has_body ? &bvh_next_ : nullptr, w.x_next, &report);
    r.seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - corrections_start).count();
    if (!prepared_[g]) continue;
    if (model_.config.network.refine_iterations > 0) {
      const double before_refine = r.seconds;  // the prediction's and the search's
      r = solve_with_contact_refresh(w.refine, *w.potential, w.inputs,
                                     bvh_built_ ? &bvh_next_ : nullptr, w.x_next);
      r.seconds += before_refine;
      r.converged = true;
      continue;
    }
    w.potential->value(w.x_next, &r.energy);
    w.potential->gradient(w.x_next, gradient_);
    double squared = gradient_.squaredNorm();
    for (int v : model_.garments[g].cloth.pinned)
      squared -= gradient_.segment<3>(3 * v).squaredNorm();
    r.gradient_norm = std::sqrt(std::max(0.0, squared));
  }
}

EdgeStrain edge_strain(const ClothModel& cloth, const Points& x) {
  EdgeStrain worst;
  const auto& edges = cloth.topology.edges;
  for (size_t k = 0; k < edges.size(); ++k) {
    const auto& e = edges[k];
    const double rest = (cloth.rest.row(e.v0) - cloth.rest.row(e.v1)).norm();
    if (!(rest > 0)) continue;
    const double ratio = (x.row(e.v0) - x.row(e.v1)).norm() / rest;
    if (ratio - 1.0 > worst.stretch) {
      worst.stretch = ratio - 1.0;
      worst.stretch_edge = static_cast<int>(k);
    }
    if (1.0 - ratio > worst.compression) {
      worst.compression = 1.0 - ratio;
      worst.compression_edge = static_cast<int>(k);
    }
  }
  return worst;
}

double max_stretch_growth(const ClothModel& cloth, const Points& from, const Points& to) {
  double worst = 0;
  for (const auto& e : cloth.topology.edges) {
    const double rest = (cloth.rest.row(e.v0) - cloth.rest.row(e.v1)).norm();
    if (!(rest > 0)) continue;
    const double stretch_to = (to.row(e.v0) - to.row(e.v1)).norm() / rest - 1.0;
    const double stretch_from = (from.row(e.v0) - from.row(e.v1)).norm() / rest - 1.0;
    worst = std::max(worst, std::max(stretch_to, 0.0) - std::max(stretch_from, 0.0));
  }
  return worst;
}

double max_edge_strain(const ClothModel& cloth, const Points& x) {
  return edge_strain(cloth, x).max();
}

std::pair<double, int> free_squared_distance(const ClothModel& cloth, const Points& a,
                                             const Points& b) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index v = 0; v < a.rows(); ++v) {
    if (cloth.is_pinned(static_cast<int>(v))) continue;
    sum += (a.row(v) - b.row(v)).squaredNorm();
    ++n;
  }
  return {sum, n};
}

namespace {

// Calls f(d, v) with the signed distance d (m, along the face normal) of each vertex v of x to
// its nearest body face within search_radius; vertices with no face that near are skipped.
template <class F>
void for_each_body_distance(const Points& x, const TriangleBVH& body_bvh, double search_radius,
                            F&& f) {
  for (Eigen::Index v = 0; v < x.rows(); ++v) {
    const Vec3 p = x.row(v).transpose();
    const NearestFace nf = body_bvh.nearest(p, search_radius);
    if (nf.face < 0) continue;
    f(face_normal(body_bvh.vertices(), body_bvh.faces(), nf.face).dot(p - nf.point),
      static_cast<int>(v));
  }
}

}  // namespace

double max_penetration(const Points& x, const TriangleBVH& body_bvh, double search_radius) {
  return deepest_penetration(x, body_bvh, search_radius).depth;
}

Penetration deepest_penetration(const Points& x, const TriangleBVH& body_bvh, double search_radius,
                                const ClothModel* cloth, Penetration* deepest_free) {
  Penetration deepest, free;
  const bool want_free = cloth != nullptr && deepest_free != nullptr;
  for_each_body_distance(x, body_bvh, search_radius, [&](double d, int v) {
    if (d < 0) ++deepest.inside;
    if (-d > deepest.depth) deepest = {-d, v, deepest.inside};
    if (want_free && -d > free.depth && !cloth->is_pinned(v)) free = {-d, v};
  });
  if (want_free) *deepest_free = free;
  return deepest;
}

NearestLink nearest_body_link(const Vec3& point, const TriangleBVH& body_bvh,
                              const std::vector<int>& vertex_link, double search_radius) {
  const NearestFace nf = body_bvh.nearest(point, search_radius);
  if (nf.face < 0) return {};
  const auto v = static_cast<size_t>(body_bvh.faces()(nf.face, 0));
  return {nf.face, v < vertex_link.size() ? vertex_link[v] : -1,
          body_bvh.face_normal(nf.face).dot(point - nf.point)};
}

double lift_out_of_body(Vec3& point, const TriangleBVH& body_bvh, double search_radius,
                        double clearance) {
  const Vec3 start = point;
  for (int round = 0; round < 4; ++round) {
    const NearestFace nf = body_bvh.nearest(point, search_radius);
    if (nf.face < 0) break;
    const Vec3 normal = body_bvh.face_normal(nf.face);
    if (normal.dot(point - nf.point) >= 0) break;
    point = nf.point + clearance * normal;
  }
  return (point - start).norm();
}

void correct_network_step(const ClothModel& cloth, const NetworkSolverConfig& config,
                          const PhysicsParams& physics, const TriangleBVH* body_next, Points& x,
                          GarmentStepReport* report) {
  // The strain limit, then the lift; where the lift moved vertices, up to three rounds more of
  // both, so that the lift's kinks are smoothed and the last word is the lift's (on the relaxed
  // model's skirt four rounds leave a third of the steps over the guard's strain bound that two
  // did, and half the stretch).
  constexpr int kRounds = 4;
  const bool lift = body_next != nullptr && config.lift_out_of_body;
  for (int round = 0; round < kRounds; ++round) {
    if (config.strain_limit > 0) {
      const StrainLimitReport limited =
          limit_edge_stretch(cloth, config.strain_limit, config.strain_limit_iterations, x);
      if (round == 0 && report != nullptr) {
        report->strain_limited_edges = limited.corrected_edges;
        report->stretch_before_limit = limited.max_stretch_before;
      }
    }
    if (!lift) break;
    double longest = 0;
    const int lifted = lift_free_vertices_out_of_body(
        x, cloth, *body_next, physics.contact_search_radius, physics.collision_eps, &longest);
    if (round == 0 && report != nullptr) {
      report->free_lifted = lifted;
      report->max_free_lift = longest;
    }
    if (lifted == 0 || !(config.strain_limit > 0)) break;
  }
}

int lift_free_vertices_out_of_body(Points& x, const ClothModel& cloth, const TriangleBVH& body_bvh,
                                   double search_radius, double clearance, double* max_lift) {
  int lifted = 0;
  double longest = 0;
  for (Eigen::Index v = 0; v < x.rows(); ++v) {
    if (cloth.is_pinned(static_cast<int>(v))) continue;
    Vec3 p = x.row(v).transpose();
    const double moved = lift_out_of_body(p, body_bvh, search_radius, clearance);
    if (moved > 0) {
      x.row(v) = p.transpose();
      ++lifted;
      longest = std::max(longest, moved);
    }
  }
  if (max_lift != nullptr) *max_lift = longest;
  return lifted;
}

int count_inside(const Points& x, const TriangleBVH& body_bvh, double search_radius) {
  return deepest_penetration(x, body_bvh, search_radius).inside;
}

}  // namespace hood_cloth
