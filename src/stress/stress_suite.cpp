#include "hood_cloth/stress/stress_suite.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <tuple>

#include "hood_cloth/core/report.h"
#include "hood_cloth/physics/blas_runtime.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/ros/scene_edit.h"
#include "hood_cloth/ros/scene_motion.h"
#include "hood_cloth/sim/steps_csv.h"

namespace hood_cloth::stress {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;
using report::fixed;
using report::median;
using report::number;

// Kinetic (velocity (x_curr - x_prev) / dt), stretching, bending and gravity energy of a garment
// state (J). `potential` is the garment's, prepared once without a body (those three terms do not
// depend on the step's inputs).
double mechanical_energy(const IncrementalPotential& potential, const Points& x_prev,
                         const Points& x_curr, double dt) {
  const ClothModel& cloth = potential.cloth();
  double kinetic = 0;
  for (Eigen::Index v = 0; v < x_curr.rows(); ++v) {
    kinetic += 0.5 * cloth.mass(v) * (x_curr.row(v) - x_prev.row(v)).squaredNorm() / (dt * dt);
  }
  return kinetic + potential.term_value(IncrementalPotential::kStretch, x_curr) +
         potential.term_value(IncrementalPotential::kBend, x_curr) +
         potential.term_value(IncrementalPotential::kGravity, x_curr);
}

// Moves the body and every frame of `f` by `offset` (world); `from_frame` > 0 moves only the
// frames from that index on (the external ones) and leaves the body.
void displace(BodyFrame& f, const Vec3& offset, int from_frame) {
  if (from_frame == 0 && f.body.rows() > 0) f.body.rowwise() += offset.transpose();
  for (size_t i = static_cast<size_t>(from_frame); i < f.frames.size(); ++i) {
    f.frames[i].pretranslate(offset);
  }
}

// Per garment: what run_stress tallies while stepping.
struct Tally {
  StressResult r;
  std::unique_ptr<IncrementalPotential> energy;
  std::deque<double> recent_strain;  // the last recover_window steps
  bool pending = false;              // an event not yet recovered from
  int event_step = 0;
  double strain_bound = 0;
  bool dead = false;  // a non-finite step ended its rollout
};

const char* bound_name(MaterialBound b) {
  switch (b) {
    case MaterialBound::kScene:
      return "scene";
    case MaterialBound::kMin:
      return "min";
    case MaterialBound::kMax:
      return "max";
    case MaterialBound::kHalfMin:
      return "min/2";
    case MaterialBound::kDoubleMax:
      return "max*2";
  }
  return "?";
}

double number_of(const nlohmann::json& j, const char* key) {
  return j.at(key).is_null() ? kNaN : j.at(key).get<double>();
}

// A count that may be unknown: -1 <-> null, and absent (a line written before it was recorded)
// reads as -1.
nlohmann::json count_or_null(int value) {
  return value < 0 ? nlohmann::json() : nlohmann::json(value);
}
int count_of(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? -1 : it->get<int>();
}

// One decimal, or a mantissa and exponent for the values of a rollout that blew up.
std::string compact(double v) {
  return std::isfinite(v) && std::abs(v) >= 1e5 ? fmt::format("{:.1e}", v) : fixed(v, 1);
}

// A weights file as results name it: relative to the root of the package that holds it (the
// same on any clone: "models/default/model.safetensors"), else absolute.
std::string model_name(const std::string& weights) {
  const std::filesystem::path file = std::filesystem::absolute(weights).lexically_normal();
  const std::string root = find_package_root(file.string());
  if (root.empty()) return file.generic_string();
  return file.lexically_relative(std::filesystem::absolute(root).lexically_normal())
      .generic_string();
}

std::string run_key(const std::string& scene, const std::string& motion,
                    const std::string& condition, const std::string& solver, int frames) {
  return fmt::format("{}|{}|{}|{}|{}", scene, motion, condition, solver, frames);
}

// A condition's place in standard_conditions(); unknown names after them all. Orders tables
// (called from sort comparators: the order is built once).
int condition_rank(const std::string& condition) {
  static const std::map<std::string, int> order = [] {
    std::map<std::string, int> m;
    for (const StressCondition& c : standard_conditions())
      m.emplace(c.name, static_cast<int>(m.size()));
    return m;
  }();
  const auto it = order.find(condition);
  return it == order.end() ? static_cast<int>(order.size()) : it->second;
}

// The network's corrections as results name them, in this order after "network": "+ls", its
// step line-searched from coasting (scene key solver.line_search); "+limit", its edges' stretch
// limited (solver.strain_limit); "+lift", the free vertices it leaves inside the body lifted out
// (solver.lift_out_of_body).
constexpr const char* kCorrections[] = {"+ls", "+limit", "+lift"};

// The solver as results name it: "newton", or "network" with its corrections.
std::string solver_label(const SceneConfig& config) {
  if (config.solver != "network") return config.solver;
  const bool on[] = {config.network.line_search, config.network.strain_limit > 0,
                     config.network.lift_out_of_body};
  std::string label = "network";
  for (size_t i = 0; i < std::size(kCorrections); ++i) {
    if (on[i]) label += kCorrections[i];
  }
  return label;
}

// The solvers hood_stress runs: the network with every subset of its corrections, then Newton.
const std::vector<std::string>& known_solvers() {
  static const std::vector<std::string> known = [] {
    std::vector<std::string> v;
    constexpr size_t n = std::size(kCorrections);
    for (size_t count = 0; count <= n; ++count) {  // by number of corrections, then in order
      for (unsigned mask = 0; mask < (1u << n); ++mask) {
        if (static_cast<size_t>(__builtin_popcount(mask)) != count) continue;
        std::string label = "network";
        for (size_t i = 0; i < n; ++i) {
          if (mask & (1u << i)) label += kCorrections[i];
        }
        v.push_back(label);
      }
    }
    v.push_back("newton");
    return v;
  }();
  return known;
}

// DIR/SCENE_MOTION_CONDITION_SOLVER + extension, with the conditions' '/' and '*' made
// file-name safe.
std::string run_file(const std::string& dir, const std::string& scene, const std::string& motion,
                     std::string condition, const std::string& solver,
                     const std::string& extension) {
  std::replace(condition.begin(), condition.end(), '/', '-');
  std::replace(condition.begin(), condition.end(), '*', 'x');
  return (std::filesystem::path(dir) /
          fmt::format("{}_{}_{}_{}{}", scene, motion, condition, solver, extension))
      .string();
}

}  // namespace

std::vector<StressCondition> standard_conditions() {
  std::vector<StressCondition> c;
  const auto add = [&](const std::string& name) -> StressCondition& {
    c.emplace_back();
    c.back().name = name;
    return c.back();
  };
  add("speed_1x");
  add("speed_2x").speed = 2.0;
  add("speed_4x").speed = 4.0;
  add("dt_1/60").dt = 1.0 / 60.0;
  add("dt_1/15").dt = 1.0 / 15.0;
  add("material_min").material = MaterialBound::kMin;
  add("material_max").material = MaterialBound::kMax;
  add("material_min/2").material = MaterialBound::kHalfMin;
  add("material_max*2").material = MaterialBound::kDoubleMax;
  add("teleport_0.5m").teleport = 0.5;
  add("jerk_0.25m").jerk = 0.25;
  return c;
}

Material bounded_material(const Material& material, const MaterialRange& range,
                          MaterialBound bound) {
  if (bound == MaterialBound::kScene) return material;
  const double f = bound == MaterialBound::kHalfMin     ? 0.5
                   : bound == MaterialBound::kDoubleMax ? 2.0
                                                        : 1.0;
  if (bound == MaterialBound::kMin || bound == MaterialBound::kHalfMin) {
    return Material{f * range.area_density_min, f * range.mu_min, f * range.lambda_min,
                    f * range.bending_min};
  }
  return Material{f * range.area_density_max, f * range.mu_max, f * range.lambda_max,
                  f * range.bending_max};
}

bool applies(const StressCondition& condition, const SceneModel& model) {
  if (condition.teleport != 0 && model.body_faces.rows() == 0) return false;
  if (condition.jerk != 0 && static_cast<int>(model.frame_names.size()) <= model.num_body_links) {
    return false;
  }
  return true;
}

std::vector<StressResult> run_stress(const SceneModel& base, SceneMotion& motion,
                                     const StressCondition& condition, int motion_frames_min,
                                     const StressOptions& options) {
  if (!applies(condition, base)) {
    throw Error(fmt::format("run_stress: {}: condition {} needs {}", base.config.path,
                            condition.name,
                            condition.teleport != 0 ? "a body" : "external frames"));
  }
  if (motion_frames_min < 1 || options.settle_frames < 1 || options.event_every < 1 ||
      options.jerk_hold < 1 || options.recover_window < 0 || !(condition.speed > 0) ||
      !(condition.dt >= 0)) {
    throw Error(fmt::format(
        "run_stress: bad options (frames {}, settle_frames {}, event_every {}, jerk_hold {}, "
        "recover_window {}, speed {}, dt {}): counts must be >= 1, speed > 0, dt >= 0",
        motion_frames_min, options.settle_frames, options.event_every, options.jerk_hold,
        options.recover_window, condition.speed, condition.dt));
  }
  const double duration = motion.motion().times.empty() ? 0.0 : motion.motion().times.back();
  if (!(duration > 0)) {
    throw Error(fmt::format("run_stress: {}: the motion {} is a single frame", base.config.path,
                            motion.motion().name));
  }

  // The scene as abused: every step solved (no rest switch, no guard), its own energy tally.
  SceneModel model = base;
  model.config.rest.enabled = false;
  model.config.fallback.enabled = false;
  model.config.network.report_energy = false;
  if (condition.dt > 0) model.config.dt = condition.dt;
  for (size_t g = 0; g < model.garments.size(); ++g) {
    set_garment_material(
        model, static_cast<int>(g),
        bounded_material(model.garments[g].cloth.material, options.range, condition.material));
  }
  const double dt = model.config.dt;
  const double motion_step = condition.speed * dt;  // s of motion per step
  const double loops = std::max(1.0, std::ceil(motion_frames_min * motion_step / duration - 1e-9));
  const int motion_frames = static_cast<int>(std::ceil(loops * duration / motion_step - 1e-9));
  const int settle = options.settle_frames;
  const int total = 2 * settle + motion_frames;
  const std::string solver = solver_label(model.config);

  std::vector<Tally> tally(model.garments.size());
  for (size_t g = 0; g < tally.size(); ++g) {
    StressResult& r = tally[g].r;
    r.scene = model.config.name;
    r.motion = motion.motion().name;
    r.garment = model.garments[g].name;
    r.condition = condition.name;
    r.solver = solver;
    r.vertices = model.garments[g].cloth.num_vertices();
    r.requested_frames = motion_frames_min;
    r.dt = dt;
    r.speed = condition.speed;
    r.motion_frames = motion_frames;
    r.steps = total;
    r.substep_steps = r.pin_lift_steps = r.free_lift_steps = 0;
    r.energy_start = r.energy_end = kNaN;
    tally[g].energy =
        std::make_unique<IncrementalPotential>(model.garments[g].cloth, model.config.physics);
    StepInputs at_rest;
    at_rest.x_prev = at_rest.x_curr = &model.garments[g].cloth.rest;
    at_rest.dt = dt;
    tally[g].energy->prepare(at_rest);
  }

  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  std::optional<StepsCsv> steps_csv;
  if (!options.steps_csv.empty()) steps_csv.emplace(model, options.steps_csv);
  std::optional<GarmentBagWriter> bag;
  if (!options.bag.empty()) bag.emplace(options.bag, model.config.body.world_frame);
  const double start_stamp = motion.motion().start_stamp;
  BodyFrame frame;
  const Vec3 x_axis = Vec3::UnitX();
  bool teleported = false;
  int jerk_left = 0;
  int events = 0;
  std::vector<double> ms;
  ms.reserve(static_cast<size_t>(total));
  const auto run_start = Clock::now();
  const auto say = [&](const std::string& s) {
    if (options.log != nullptr) *options.log << "[hood_stress] " << s << std::endl;
  };
  say(fmt::format("{} {} {}: {} steps ({} motion frames at {}x, dt {:.4g} s, material {})",
                  model.config.name, condition.name, solver, total, motion_frames, condition.speed,
                  dt, bound_name(condition.material)));

  for (int k = 1; k <= total; ++k) {
    const int j = k - settle;  // motion frame, <= 0 and > motion_frames: settling
    bool event = false;
    if (j <= 0) {
      motion.body_at(0.0, frame);
    } else if (j >= motion_frames) {
      motion.body_at(duration, frame);  // the motion's end, where the loops stop
    } else {
      motion.body_at(std::fmod(j * motion_step, duration), frame);
      event = j % options.event_every == 0 && (condition.teleport != 0 || condition.jerk != 0);
    }
    if (event) {
      ++events;
      if (condition.teleport != 0) teleported = !teleported;
      if (condition.jerk != 0) jerk_left = options.jerk_hold;
    }
    if (teleported) displace(frame, condition.teleport * x_axis, 0);
    if (jerk_left > 0) {
      displace(frame, condition.jerk * x_axis, model.num_body_links);
      --jerk_left;
    }
    frame.time = k * dt;
    const auto t0 = Clock::now();
    sim.step(state, frame);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (steps_csv) steps_csv->write(sim, state);
    for (size_t g = 0; bag && g < tally.size(); ++g) {
      if (tally[g].dead) continue;
      bag->write(start_stamp + frame.time, model.garments[g].name, state.x_curr[g],
                 (state.x_curr[g] - state.x_prev[g]) / dt, model.garments[g].cloth.faces);
    }

    bool all_dead = true;
    for (size_t g = 0; g < tally.size(); ++g) {
      Tally& t = tally[g];
      if (t.dead) continue;
      StressResult& r = t.r;
      const GarmentStepReport& rep = state.last_reports[g];
      if (!rep.finite || !state.x_curr[g].allFinite()) {
        // Nothing after a non-finite state is meaningful: the remaining steps count as NaN.
        t.dead = true;
        r.first_nan_frame = k;
        r.nan_frames = total - k + 1;
        r.guard_frames += total - k + 1;
        r.energy_end = r.energy_drift = r.drift_mm = r.end_speed = kNaN;
        if (t.pending) ++r.unrecovered_events;
        t.pending = false;
        continue;
      }
      all_dead = false;
      const FallbackConfig& guard = base.config.fallback;
      if (rep.max_edge_strain > guard.max_edge_strain ||
          rep.max_free_penetration > guard.max_penetration) {
        ++r.guard_frames;
      }
      if (rep.max_edge_strain > r.max_edge_strain) r.max_strain_step = k;
      r.max_edge_strain = std::max(r.max_edge_strain, rep.max_edge_strain);
      r.max_edge_stretch = std::max(r.max_edge_stretch, rep.max_edge_stretch);
      r.max_penetration = std::max(r.max_penetration, rep.max_penetration);
      r.substep_steps += rep.substeps > 1 ? 1 : 0;
      r.pin_lift_steps += rep.pins_lifted > 0 ? 1 : 0;
      r.free_lift_steps += rep.free_lifted > 0 ? 1 : 0;
      if (event) {
        if (t.pending) ++r.unrecovered_events;
        t.pending = true;
        t.event_step = k;
        t.strain_bound = options.recover_strain;
        for (const double s : t.recent_strain) t.strain_bound = std::max(t.strain_bound, s);
        ++r.events;
      }
      if (t.pending && rep.max_penetration <= options.recover_penetration &&
          rep.max_edge_strain <= t.strain_bound) {
        r.max_recover_frames = std::max(r.max_recover_frames, k - t.event_step);
        t.pending = false;
      }
      t.recent_strain.push_back(rep.max_edge_strain);
      if (static_cast<int>(t.recent_strain.size()) > options.recover_window) {
        t.recent_strain.pop_front();
      }
      if (k == settle || k == total) {
        const double e = mechanical_energy(*t.energy, state.x_prev[g], state.x_curr[g], dt);
        (k == settle ? r.energy_start : r.energy_end) = e;
      }
      if (k == total) {
        r.end_speed = (state.x_curr[g] - state.x_prev[g]).rowwise().norm().maxCoeff() / dt;
      }
    }
    if (all_dead) break;
    if (k % 1000 == 0) {
      const double s = std::chrono::duration<double>(Clock::now() - run_start).count();
      say(fmt::format("{} {} {}: step {}/{}, {:.1f} steps/s", model.config.name, condition.name,
                      solver, k, total, k / s));
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - run_start).count();
  if (steps_csv) steps_csv->finish();
  if (bag) bag->close();
  std::vector<StressResult> out;
  for (size_t g = 0; g < tally.size(); ++g) {
    StressResult r = tally[g].r;
    if (tally[g].pending) ++r.unrecovered_events;
    if (model.body_faces.rows() == 0) r.max_penetration = kNaN;  // no body to be inside
    r.weight = model.garments[g].cloth.mass.sum() * model.config.physics.gravity;
    if (!tally[g].dead) {
      r.energy_drift = r.energy_end - r.energy_start;
      r.drift_mm = r.weight > 0 ? 1e3 * r.energy_drift / r.weight : kNaN;
    }
    r.events = std::max(r.events, events);  // a garment that died early still saw them
    r.median_ms = median(ms);
    r.seconds = seconds;
    out.push_back(std::move(r));
  }
  return out;
}

std::string result_line(const StressResult& r) {
  nlohmann::json j;
  j["scene"] = r.scene;
  j["motion"] = r.motion;
  j["garment"] = r.garment;
  j["condition"] = r.condition;
  j["solver"] = r.solver;
  j["model"] = r.model.empty() ? nlohmann::json() : nlohmann::json(r.model);
  j["vertices"] = r.vertices;
  j["requested_frames"] = r.requested_frames;
  j["dt"] = r.dt;
  j["speed"] = r.speed;
  j["motion_frames"] = r.motion_frames;
  j["steps"] = r.steps;
  j["nan_frames"] = r.nan_frames;
  j["first_nan_frame"] = r.first_nan_frame;
  j["guard_frames"] = r.guard_frames;
  j["max_edge_strain"] = number(r.max_edge_strain);
  j["max_edge_stretch"] = number(r.max_edge_stretch);
  j["max_strain_step"] = count_or_null(r.max_strain_step);
  j["max_penetration_m"] = number(r.max_penetration);
  j["energy_start_j"] = number(r.energy_start);
  j["energy_end_j"] = number(r.energy_end);
  j["energy_drift_j"] = number(r.energy_drift);
  j["energy_drift_mm"] = number(r.drift_mm);
  j["weight_n"] = number(r.weight);
  j["end_speed_m_s"] = number(r.end_speed);
  j["events"] = r.events;
  j["max_recover_frames"] = r.max_recover_frames;
  j["unrecovered_events"] = r.unrecovered_events;
  j["median_ms"] = number(r.median_ms);
  j["seconds"] = number(r.seconds);
  j["blas_threads"] = count_or_null(r.blas_threads);
  j["substep_steps"] = count_or_null(r.substep_steps);
  j["pin_lift_steps"] = count_or_null(r.pin_lift_steps);
  j["free_lift_steps"] = count_or_null(r.free_lift_steps);
  return j.dump();
}

StressResult parse_result_line(const std::string& line) {
  StressResult r;
  try {
    const nlohmann::json j = nlohmann::json::parse(line);
    r.scene = j.at("scene").get<std::string>();
    r.motion = j.at("motion").get<std::string>();
    r.garment = j.at("garment").get<std::string>();
    r.condition = j.at("condition").get<std::string>();
    r.solver = j.at("solver").get<std::string>();
    if (j.contains("model") && !j.at("model").is_null()) r.model = j.at("model").get<std::string>();
    r.vertices = j.at("vertices").get<int>();
    r.requested_frames = j.at("requested_frames").get<int>();
    r.dt = j.at("dt").get<double>();
    r.speed = j.at("speed").get<double>();
    r.motion_frames = j.at("motion_frames").get<int>();
    r.steps = j.at("steps").get<int>();
    r.nan_frames = j.at("nan_frames").get<int>();
    r.first_nan_frame = j.at("first_nan_frame").get<int>();
    r.guard_frames = j.at("guard_frames").get<int>();
    r.max_edge_strain = number_of(j, "max_edge_strain");
    r.max_edge_stretch = number_of(j, "max_edge_stretch");
    r.max_strain_step = count_of(j, "max_strain_step");
    r.max_penetration = number_of(j, "max_penetration_m");
    r.energy_start = number_of(j, "energy_start_j");
    r.energy_end = number_of(j, "energy_end_j");
    r.energy_drift = number_of(j, "energy_drift_j");
    r.drift_mm = number_of(j, "energy_drift_mm");
    // Lines written before the weight was recorded: the one their drift in J and in mm implies.
    if (j.contains("weight_n")) {
      r.weight = number_of(j, "weight_n");
    } else {
      r.weight =
          std::isfinite(r.drift_mm) && r.drift_mm != 0 ? 1e3 * r.energy_drift / r.drift_mm : kNaN;
    }
    r.end_speed = j.contains("end_speed_m_s") ? number_of(j, "end_speed_m_s") : kNaN;
    r.events = j.at("events").get<int>();
    r.max_recover_frames = j.at("max_recover_frames").get<int>();
    r.unrecovered_events = j.at("unrecovered_events").get<int>();
    r.median_ms = number_of(j, "median_ms");
    r.seconds = number_of(j, "seconds");
    r.blas_threads = count_of(j, "blas_threads");
    r.substep_steps = count_of(j, "substep_steps");
    r.pin_lift_steps = count_of(j, "pin_lift_steps");
    r.free_lift_steps = count_of(j, "free_lift_steps");
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("stress result line: {}", e.what()));
  }
  return r;
}

std::string stress_json(const std::vector<StressResult>& results, const std::string& command,
                        const std::string& machine) {
  nlohmann::json j;
  j["run"] = {{"command", command}, {"machine", machine}};
  j["results"] = nlohmann::json::array();
  for (const StressResult& r : results)
    j["results"].push_back(nlohmann::json::parse(result_line(r)));
  return j.dump(2) + "\n";
}

std::string stress_csv(const std::vector<StressResult>& results) {
  std::string s =
      "scene,motion,garment,vertices,condition,solver,dt,speed,motion_frames,steps,nan_frames,"
      "first_nan_frame,guard_frames,max_edge_strain,max_edge_stretch,max_penetration_mm,"
      "energy_start_j,energy_end_j,energy_drift_j,energy_drift_mm,end_speed_m_s,events,"
      "max_recover_frames,unrecovered_events,median_ms,seconds,weight_n\n";
  const auto g = [](double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : ""; };
  for (const StressResult& r : results) {
    s += fmt::format(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
        r.scene, r.motion, r.garment, r.vertices, r.condition, r.solver, g(r.dt), g(r.speed),
        r.motion_frames, r.steps, r.nan_frames, r.first_nan_frame, r.guard_frames,
        g(r.max_edge_strain), g(r.max_edge_stretch), g(1e3 * r.max_penetration), g(r.energy_start),
        g(r.energy_end), g(r.energy_drift), g(r.drift_mm), g(r.end_speed), r.events,
        r.max_recover_frames, r.unrecovered_events, g(r.median_ms), g(r.seconds), g(r.weight));
  }
  return s;
}

std::string stress_table(const std::vector<StressResult>& results) {
  // Garment by garment, the conditions in the suite's order, the solvers side by side.
  std::vector<const StressResult*> rows;
  for (const StressResult& r : results) rows.push_back(&r);
  std::stable_sort(rows.begin(), rows.end(), [&](const StressResult* a, const StressResult* b) {
    const auto rank = [](const StressResult* r) { return condition_rank(r->condition); };
    return std::make_tuple(a->garment, a->motion, rank(a), a->solver, -a->motion_frames) <
           std::make_tuple(b->garment, b->motion, rank(b), b->solver, -b->motion_frames);
  });
  std::string s;
  std::string last;
  for (const StressResult* r : rows) {
    const std::string head =
        fmt::format("{} ({} vertices) on {}", r->garment, r->vertices, r->motion);
    if (head != last) {
      s += fmt::format(
          "\n{}\n  {:<15} {:<10} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>9} {:>7} {:>5}\n", head,
          "condition", "solver", "frames", "ms", "NaN", "guard", "strain", "pen mm", "drift mm",
          "recover", "unrec");
      last = head;
    }
    s += fmt::format("  {:<15} {:<10} {:>7} {:>7} {:>6} {:>6} {:>6}% {:>7} {:>9} {:>7} {:>5}\n",
                     r->condition, r->solver, r->motion_frames, fixed(r->median_ms, 1),
                     r->nan_frames, r->guard_frames, compact(100 * r->max_edge_strain),
                     compact(1e3 * r->max_penetration), compact(r->drift_mm),
                     r->events == 0 ? std::string("-") : std::to_string(r->max_recover_frames),
                     r->events == 0 ? std::string("-") : std::to_string(r->unrecovered_events));
  }
  s +=
      "\nframes: motion frames (whole loops), between two settles at rest; ms: median step;\n"
      "NaN: steps with a non-finite vertex (a rollout stops at its first); guard: steps the\n"
      "node's fallback guard would have replaced; strain: max |l/l_rest - 1|; pen: deepest vertex\n"
      "in the body; drift: mechanical energy after the last settle minus after the first, as mm "
      "of\n"
      "the garment's centre-of-mass height; recover: most frames from an event to recovery;\n"
      "unrec: events not recovered from before the next.\n";
  return s;
}

std::string stress_markdown(const std::vector<StressResult>& results) {
  std::vector<std::string> garments;  // in the order they first appear
  for (const StressResult& r : results) {
    if (std::find(garments.begin(), garments.end(), r.garment) == garments.end()) {
      garments.push_back(r.garment);
    }
  }
  const auto sorted = [&](auto keep) {
    std::vector<const StressResult*> rows;
    for (const StressResult& r : results) {
      if (keep(r)) rows.push_back(&r);
    }
    const auto rank = [&](const StressResult* r) {
      const auto g = std::find(garments.begin(), garments.end(), r->garment) - garments.begin();
      return std::make_tuple(g, r->motion, condition_rank(r->condition));
    };
    std::stable_sort(rows.begin(), rows.end(), [&](const StressResult* a, const StressResult* b) {
      return rank(a) < rank(b);
    });
    return rows;
  };
  const auto pen = [](const StressResult* r) { return compact(1e3 * r->max_penetration); };
  const auto strain = [](const StressResult* r) { return compact(100 * r->max_edge_strain) + "%"; };
  const auto recover = [](const StressResult* r) {
    if (r->events == 0) return std::string("-");
    if (r->unrecovered_events == 0) return std::to_string(r->max_recover_frames);
    return fmt::format("{} ({} of {} not)", r->max_recover_frames, r->unrecovered_events,
                       r->events);
  };

  // Newton's first settle under each condition: the garment's rest state there (it is the same
  // in Newton's runs of any length).
  std::map<std::string, double> rest_energy;
  for (const StressResult& r : results) {
    if (r.solver == "newton" && std::isfinite(r.energy_start)) {
      rest_energy.emplace(run_key(r.scene, r.motion, r.condition, "", 0), r.energy_start);
    }
  }
  // An energy of `r` above that rest state, as mm of the garment's rise; "-" when unknown.
  const auto over_rest = [&](const StressResult* r, double energy) {
    const auto rest = rest_energy.find(run_key(r->scene, r->motion, r->condition, "", 0));
    if (rest == rest_energy.end() || !(r->weight > 0) || !std::isfinite(energy)) {
      return std::string("-");
    }
    return compact(1e3 * (energy - rest->second) / r->weight);
  };
  // After the first settle and after the last one.
  const auto settle_end = [&](const StressResult* r) {
    return over_rest(r, r->energy_start) + " / " + over_rest(r, r->energy_end);
  };

  // The networks' weights, where the lines recorded them.
  std::vector<std::string> models;
  for (const StressResult& r : results) {
    if (!r.model.empty() && std::find(models.begin(), models.end(), r.model) == models.end()) {
      models.push_back(r.model);
    }
  }
  std::string s =
      models.empty() ? std::string() : fmt::format("Network: `{}`.\n\n", fmt::join(models, "`, `"));
  s += "| garment | condition | frames | NaN | guard | strain | pen mm | drift mm "
       "| end over rest mm | recover |\n"
       "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StressResult* r : sorted(
           [](const StressResult& r) { return r.solver == "network" && r.requested_frames > 1; })) {
    s += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r->garment,
                     r->condition, r->motion_frames, r->nan_frames, r->guard_frames, strain(r),
                     pen(r), compact(r->drift_mm), over_rest(r, r->energy_end), recover(r));
  }
  s += "\n| garment | condition | frames | network: guard | strain | pen mm | drift mm | recover "
       "| Newton: NaN | strain | pen mm | drift mm | recover | Newton ms/step |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, const StressResult*> by_key;  // the last run of each key
  for (const StressResult& r : results) {
    by_key[run_key(r.scene, r.motion, r.condition, r.solver, r.requested_frames)] = &r;
  }
  // The plain network's run on the same frames as `r`; nullptr when there is none.
  const auto network_beside = [&](const StressResult* r) -> const StressResult* {
    const auto it =
        by_key.find(run_key(r->scene, r->motion, r->condition, "network", r->requested_frames));
    return it == by_key.end() ? nullptr : it->second;
  };
  for (const StressResult* n : sorted([](const StressResult& r) { return r.solver == "newton"; })) {
    const StressResult* net = network_beside(n);
    const auto cell = [&](auto f) { return net ? f(net) : std::string("-"); };
    s += fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", n->garment,
        n->condition, n->motion_frames,
        cell([](const StressResult* r) { return std::to_string(r->guard_frames); }), cell(strain),
        cell(pen), cell([](const StressResult* r) { return compact(r->drift_mm); }), cell(recover),
        n->nan_frames, strain(n), pen(n), compact(n->drift_mm), recover(n), fixed(n->median_ms, 0));
  }
  // Each variant of the network beside the plain one, in a table of its own.
  for (const std::string& variant : known_solvers()) {
    if (variant == "network" || variant == "newton") continue;
    const std::vector<const StressResult*> runs =
        sorted([&](const StressResult& r) { return r.solver == variant; });
    if (runs.empty()) continue;
    s += fmt::format(
        "\n| garment | condition | frames | network: guard | strain | pen mm | over rest mm "
        "| {}: NaN | guard | strain | pen mm | over rest mm | recover | ms/step |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        variant);
    for (const StressResult* l : runs) {
      const StressResult* net = network_beside(l);
      const auto cell = [&](auto f) { return net ? f(net) : std::string("-"); };
      s += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                       l->garment, l->condition, l->motion_frames,
                       cell([](const StressResult* r) { return std::to_string(r->guard_frames); }),
                       cell(strain), cell(pen), cell(settle_end), l->nan_frames, l->guard_frames,
                       strain(l), pen(l), settle_end(l), recover(l), fixed(l->median_ms, 1));
    }
  }
  return s;
}

int run_stress_command(const StressCommandOptions& options) {
  if (options.frames < 1 || options.newton_frames < 1 || options.threads < 0) {
    throw Error("hood_stress: --frames and --newton-frames must be >= 1, --threads >= 0");
  }
  if (options.blas_threads < 1) throw Error("hood_stress: --blas-threads must be >= 1");
  std::vector<StressCondition> conditions;
  for (const StressCondition& c : standard_conditions()) {
    if (options.conditions.empty() ||
        std::find(options.conditions.begin(), options.conditions.end(), c.name) !=
            options.conditions.end()) {
      conditions.push_back(c);
    }
  }
  for (const std::string& name : options.conditions) {
    if (std::none_of(conditions.begin(), conditions.end(),
                     [&](const StressCondition& c) { return c.name == name; })) {
      std::string known;
      for (const StressCondition& c : standard_conditions()) known += " " + c.name;
      throw Error(fmt::format("hood_stress: unknown condition '{}' (known:{})", name, known));
    }
  }
  for (const std::string& s : options.solvers) {
    const auto& known = known_solvers();
    if (std::find(known.begin(), known.end(), s) == known.end()) {
      throw Error(fmt::format("hood_stress: unknown solver '{}' ({})", s, fmt::join(known, ", ")));
    }
  }

  // Runs already done (a restart resumes).
  std::vector<StressResult> results;
  std::set<std::string> done;
  const std::string lines_path = options.output.empty() ? "" : options.output + ".jsonl";
  if (!lines_path.empty() && std::filesystem::exists(lines_path)) {
    std::ifstream in(lines_path);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.empty()) continue;
      try {
        results.push_back(parse_result_line(line));
      } catch (const Error& e) {
        throw Error(fmt::format("{}:{}: {}", lines_path, number, e.what()));
      }
      const StressResult& r = results.back();
      done.insert(run_key(r.scene, r.motion, r.condition, r.solver, r.requested_frames));
    }
  }
  if (!options.output.empty()) {
    const std::filesystem::path prefix(options.output);
    if (prefix.has_parent_path()) std::filesystem::create_directories(prefix.parent_path());
  }

  if (options.report_only && lines_path.empty()) {
    throw Error("hood_stress: --report-only needs --output");
  }
  // The pool the runs below use, set once: each result line records it.
  const int blas_threads =
      options.report_only
          ? -1
          : use_blas_threads(options.blas_threads, "hood_stress", std::cerr).threads;
  for (const std::string& spec : options.report_only ? std::vector<std::string>{} : options.cases) {
    const auto [scene_path, motion_bag] = parse_scene_case(spec);
    SceneConfig config = SceneConfig::load(scene_path);
    config.solver = "newton";
    const SceneModel newton = SceneModel::build(config);
    // The network's scenes, built when first needed: plain and line-searched.
    std::map<std::string, std::unique_ptr<SceneModel>> networks;
    // The scene on the network solver with the model its runs use, resolved once; each variant
    // adds its corrections. Lines of another model under the same prefix would be taken for its
    // runs (and skipped as done) and tabulated with them: refused.
    std::optional<SceneConfig> network_base;
    std::string model;
    if (std::any_of(options.solvers.begin(), options.solvers.end(),
                    [](const std::string& solver) { return solver != "newton"; })) {
      network_base = config;
      override_solver(*network_base, "network", options.weights,
                      std::filesystem::current_path().string(), "hood_stress --weights");
      model = model_name(network_base->network.weights);
      for (const StressResult& earlier : results) {
        if (earlier.scene == config.name && !earlier.model.empty() && earlier.model != model) {
          throw Error(
              fmt::format("hood_stress: {} holds runs of {} with the model {}, this run's is {}: "
                          "give another --output",
                          lines_path, config.name, earlier.model, model));
        }
      }
    }
    SceneMotion motion(newton, motion_bag);
    for (const StressCondition& c : conditions) {
      if (!applies(c, newton)) continue;
      for (const std::string& solver : options.solvers) {
        const int frames = solver == "newton" ? options.newton_frames : options.frames;
        if (done.count(run_key(config.name, motion.motion().name, c.name, solver, frames))) {
          continue;
        }
        if (solver != "newton" && !networks[solver]) {
          SceneConfig net = *network_base;
          net.network.threads = options.threads;
          net.network.line_search = solver.find("+ls") != std::string::npos;
          net.network.lift_out_of_body = solver.find("+lift") != std::string::npos;
          if (solver.find("+limit") != std::string::npos) {
            net.network.strain_limit = options.strain_limit;
          }
          net.validate();
          networks[solver] = std::make_unique<SceneModel>(SceneModel::build(net));
        }
        StressOptions suite = options.suite;
        suite.log = &std::cerr;
        const auto file = [&](const std::string& dir, const std::string& extension) {
          return dir.empty()
                     ? std::string()
                     : run_file(dir, config.name, motion.motion().name, c.name, solver, extension);
        };
        suite.steps_csv = file(options.steps_csv_dir, ".steps.csv");
        suite.bag = file(options.bag_dir, ".bag");
        const std::vector<StressResult> run =
            run_stress(solver == "newton" ? newton : *networks[solver], motion, c, frames, suite);
        for (StressResult r : run) {
          r.blas_threads = blas_threads;
          if (solver != "newton") r.model = model;
          if (!lines_path.empty()) {
            std::ofstream out(lines_path, std::ios::app);
            out << result_line(r) << "\n";
            if (!out) throw Error("hood_stress: cannot write " + lines_path);
          }
          results.push_back(r);
        }
      }
    }
  }

  const std::string table = stress_table(results);
  std::cout << table;
  if (!options.output.empty()) {
    const auto write = [&](const std::string& ext, const std::string& text) {
      report::write_output(options.output, ext, text, "hood_stress");
    };
    write(".json", stress_json(results, options.command, options.machine));
    write(".csv", stress_csv(results));
    write(".txt", fmt::format("$ {}\n# {}\n", options.command, options.machine) + table);
    write(".md", stress_markdown(results));
  }
  return 0;
}

}  // namespace hood_cloth::stress
