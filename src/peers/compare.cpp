#include "hood_cloth/peers/compare.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string_view>

#include "hood_cloth/core/report.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/physics/blas_runtime.h"
#include "hood_cloth/ros/scene_motion.h"
#include "hood_cloth/viz/plot.h"

namespace hood_cloth::peers {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;
using report::fixed;
using report::median;
using report::number;

// RMS over the free vertices of |a - b|, mm.
double rms_mm(const Points& a, const Points& b, const ClothModel& cloth) {
  const auto [sum, n] = free_squared_distance(cloth, a, b);
  return n > 0 ? 1e3 * std::sqrt(sum / n) : kNaN;
}

// Per-frame measures of one method's rollout, against the body and the Newton rollout.
class Tally {
 public:
  Tally(const SceneModel& model, int garment, const std::vector<TriangleBVH>* bvh,
        const std::vector<Points>* reference, const std::vector<int>& compare_frames, int frames)
      : model_(model),
        cloth_(model.garments[static_cast<size_t>(garment)].cloth),
        bvh_(bvh),
        reference_(reference),
        compare_frames_(compare_frames),
        frames_(frames) {}

  void add(MethodResult& r, int k, const Points& x, double ms) {
    r.frames = k;
    ms_.push_back(ms);
    if (!x.allFinite()) {
      ++r.nan_frames;
    } else {
      r.max_edge_strain = std::max(r.max_edge_strain, max_edge_strain(cloth_, x));
      if (!bvh_->empty()) {
        const TriangleBVH& b = (*bvh_)[static_cast<size_t>(k)];
        const double radius = model_.config.physics.contact_search_radius;
        r.max_penetration = std::max(r.max_penetration, max_penetration(x, b, radius));
        inside_ += count_inside(x, b, radius);
      }
    }
    vertex_frames_ += static_cast<double>(x.rows());
    for (size_t i = 0; i < compare_frames_.size(); ++i) {
      if (compare_frames_[i] == k && reference_ != nullptr) {
        r.rms_mm[i] = rms_mm(x, (*reference_)[static_cast<size_t>(k)], cloth_);
      }
    }
    if (k == frames_ && reference_ != nullptr) {
      r.rms_mm.back() = rms_mm(x, (*reference_)[static_cast<size_t>(k)], cloth_);
    }
  }
  void finish(MethodResult& r) const {
    r.median_ms = median(ms_);
    r.inside_share = vertex_frames_ > 0 ? inside_ / vertex_frames_ : 0;
    if (bvh_->empty()) r.max_penetration = r.inside_share = kNaN;  // no body
  }

 private:
  const SceneModel& model_;
  const ClothModel& cloth_;
  const std::vector<TriangleBVH>* bvh_;
  const std::vector<Points>* reference_;
  std::vector<int> compare_frames_;
  int frames_;
  std::vector<double> ms_;
  double inside_ = 0, vertex_frames_ = 0;
};

void dump(const CompareOptions& o, const ClothModel& cloth, const std::string& garment,
          const std::string& method, const Points& x) {
  if (o.dump_dir.empty()) return;
  std::filesystem::create_directories(o.dump_dir);
  save_mesh(TriMesh{x, cloth.faces}, o.dump_dir + "/" + garment + "_" + method + ".obj");
}

// K of a method "newtonK" (K >= 1 Newton iterations per step), else 0.
int newton_cap(const std::string& method) {
  constexpr std::string_view kPrefix = "newton";
  if (method.size() <= kPrefix.size() || method.compare(0, kPrefix.size(), kPrefix) != 0) return 0;
  int k = 0;
  for (size_t i = kPrefix.size(); i < method.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(method[i])) || k > 1000) return 0;
    k = 10 * k + (method[i] - '0');
  }
  return k;
}

}  // namespace

SceneModel truncated_newton_model(const SceneModel& model, int iterations) {
  if (iterations < 1) {
    throw Error(fmt::format("truncated_newton_model: iterations must be >= 1, got {}", iterations));
  }
  SceneModel capped = model;
  capped.config.newton.max_iterations = iterations;
  capped.config.newton.contact_rounds = 0;
  capped.config.substeps.max = 1;
  return capped;
}

CaseResult compare_case(const SceneModel& model, int garment, const std::vector<BodyFrame>& frames,
                        const CompareOptions& options) {
  if (garment < 0 || garment >= static_cast<int>(model.garments.size())) {
    throw Error(fmt::format("compare_case: garment index {} out of range ({} garments)", garment,
                            model.garments.size()));
  }
  if (frames.size() < 2) throw Error("compare_case: needs the start frame and at least one more");
  if (model.config.solver != "newton") {
    throw Error(fmt::format("compare_case: {}: the reference needs solver.type newton (got {})",
                            model.config.path, model.config.solver));
  }
  const auto g = static_cast<size_t>(garment);
  const int n = std::min(options.frames, static_cast<int>(frames.size()) - 1);
  CaseResult c;
  c.scene = model.config.path;
  c.garment = model.garments[g].name;
  c.vertices = model.garments[g].cloth.num_vertices();
  c.dt = model.config.dt;
  c.frames = n;
  c.has_body = model.body_faces.rows() > 0 && frames[0].body.rows() > 0;
  for (const int f : options.compare_frames) {
    if (f >= 1 && f < n) c.compare_frames.push_back(f);
  }
  const auto say = [&](const std::string& s) {
    if (options.log != nullptr) *options.log << "[hood_peers] " << s << std::endl;
  };
  std::vector<TriangleBVH> bvh;
  if (c.has_body) {
    for (int k = 0; k <= n; ++k) {
      bvh.emplace_back(frames[static_cast<size_t>(k)].body, model.body_faces);
    }
  }
  const auto fresh = [&](const std::string& method) {
    MethodResult r;
    r.method = method;
    r.rms_mm.assign(c.compare_frames.size() + 1, kNaN);
    return r;
  };

  // A rollout of `m` through the Simulator, tallied against the reference (its positions are
  // appended to *record first when given: the reference run itself). Returns the steps whose
  // Newton solve converged.
  std::vector<Points> reference;
  const auto roll_out = [&](const SceneModel& m, MethodResult& r, std::vector<Points>* record,
                            SceneState& state) {
    say(fmt::format("{}: {}, {} frames", c.garment, r.method, n));
    Simulator sim(m);
    sim.reset(state);
    if (record != nullptr) record->push_back(state.x_curr[g]);
    Tally tally(model, garment, &bvh, &reference, c.compare_frames, n);
    int converged = 0;
    for (int k = 1; k <= n; ++k) {
      const auto t0 = Clock::now();
      sim.step(state, frames[static_cast<size_t>(k)]);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (record != nullptr) record->push_back(state.x_curr[g]);
      converged += state.last_reports[g].newton.converged ? 1 : 0;
      tally.add(r, k, state.x_curr[g], ms);
    }
    tally.finish(r);
    dump(options, model.garments[g].cloth, c.garment, r.method, state.x_curr[g]);
    return converged;
  };

  // The Newton reference: the Simulator's converged implicit steps.
  {
    MethodResult r = fresh("newton");
    SceneState state;
    const int converged = roll_out(model, r, &reference, state);
    r.note = fmt::format(
        "hood_cloth NewtonSolver (CHOLMOD), max {} iterations, relative "
        "tolerance {:.3g}; {} of {} steps unconverged",
        model.config.newton.max_iterations, model.config.newton.relative_tolerance, n - converged,
        n);
    if (std::find(options.methods.begin(), options.methods.end(), "newton") !=
        options.methods.end()) {
      c.methods.push_back(r);
    }
  }

  for (const std::string& method : options.methods) {
    if (method == "newton") continue;
    MethodResult r = fresh(method);
    if (const int cap = newton_cap(method); cap > 0) {
      // The same Simulator, each step stopped after `cap` Newton iterations (or at convergence).
      const SceneModel capped = truncated_newton_model(model, cap);
      SceneState state;
      const int converged = roll_out(capped, r, nullptr, state);
      r.note = fmt::format(
          "hood_cloth NewtonSolver stopped after {} iteration(s) per step; {} of {} steps "
          "converged within them",
          cap, converged, n);
      c.methods.push_back(r);
      continue;
    }
    if (method == "network") {
      // The project's networks through the same Simulator (each one's fallback guard as
      // configured).
      if (options.networks.empty()) {
        r.applicable = false;
        r.note = "no network model given";
        c.methods.push_back(r);
        continue;
      }
      for (const NetworkRun& run : options.networks) {
        if (run.model == nullptr)
          throw Error("compare_case: network '" + run.label + "' has no scene");
        MethodResult rn =
            fresh(run.label.empty() || run.label.front() == '+' ? "network" + run.label
                                                                : "network:" + run.label);
        const SceneModel& net = *run.model;
        SceneState state;
        roll_out(net, rn, nullptr, state);
        rn.note = fmt::format(
            "hood_cloth network {} on the InferenceEngine ({} thread(s)), {}{} Newton "
            "iteration(s) from its step, fallback guard {}: {} of {} steps replaced by Newton's",
            net.config.network.weights, net.config.network.threads,
            net.config.network.line_search ? "line-searched, " : "",
            net.config.network.refine_iterations, net.config.fallback.enabled ? "on" : "off",
            state.fallback_steps[g], n);
        say(fmt::format("{}: {}: {}", c.garment, rn.method, rn.note));
        c.methods.push_back(rn);
      }
      continue;
    }
    std::unique_ptr<Peer> peer;
    try {
      const PeerScene scene = peer_scene(model, garment);
      if (method == "bullet") {
        peer = make_bullet_peer(scene, options.bullet);
      } else if (method == "mujoco") {
        peer = make_mujoco_peer(scene, options.mujoco);
      } else {
        throw Error(fmt::format(
            "hood_peers: unknown method '{}' (newton, newton<K> for K iterations, network, "
            "bullet, mujoco)",
            method));
      }
    } catch (const PeerError& e) {
      r.applicable = false;
      r.note = e.what();
      say(fmt::format("{}: {} not applicable: {}", c.garment, method, e.what()));
      c.methods.push_back(r);
      continue;
    }
    r.note = peer->setup();
    say(fmt::format("{}: {}, {} frames: {}", c.garment, method, n, r.note));
    Tally tally(model, garment, &bvh, &reference, c.compare_frames, n);
    for (int k = 1; k <= n; ++k) {
      const auto t0 = Clock::now();
      const Points& x = peer->step(frames[static_cast<size_t>(k)].frames);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      tally.add(r, k, x, ms);
    }
    tally.finish(r);
    if (!peer->diagnostics().empty()) {
      r.note += "; " + peer->diagnostics();
      say(fmt::format("{}: {}: {}", c.garment, method, peer->diagnostics()));
    }
    dump(options, model.garments[g].cloth, c.garment, method, peer->positions());
    c.methods.push_back(r);
  }
  return c;
}

std::string compare_json(const std::vector<CaseResult>& cases, const std::string& command,
                         const std::string& machine, const nlohmann::json& blas) {
  nlohmann::json out;
  out["run"] = {{"command", command}, {"machine", machine}};
  if (!blas.is_null()) out["run"]["blas"] = blas;
  out["cases"] = nlohmann::json::array();
  for (const CaseResult& c : cases) {
    nlohmann::json jc = {
        {"name", c.name},     {"scene", c.scene},       {"garment", c.garment},
        {"motion", c.motion}, {"vertices", c.vertices}, {"has_body", c.has_body},
        {"dt", c.dt},         {"frames", c.frames},     {"compare_frames", c.compare_frames}};
    jc["methods"] = nlohmann::json::array();
    for (const MethodResult& r : c.methods) {
      nlohmann::json jr = {{"method", r.method}, {"applicable", r.applicable}, {"note", r.note}};
      if (r.applicable) {
        nlohmann::json rms = nlohmann::json::object();
        for (size_t i = 0; i < c.compare_frames.size(); ++i) {
          rms[fmt::format("frame_{}", c.compare_frames[i])] = number(r.rms_mm[i]);
        }
        rms["end"] = number(r.rms_mm.back());
        jr.update({{"frames", r.frames},
                   {"median_ms_per_frame", number(r.median_ms)},
                   {"rms_to_newton_mm", rms},
                   {"max_edge_strain", number(r.max_edge_strain)},
                   {"max_penetration_m", number(r.max_penetration)},
                   {"inside_share", number(r.inside_share)},
                   {"nan_frames", r.nan_frames}});
      }
      jc["methods"].push_back(jr);
    }
    out["cases"].push_back(jc);
  }
  return out.dump(2) + "\n";
}

std::string compare_csv(const std::vector<CaseResult>& cases) {
  std::string s =
      "case,garment,motion,vertices,method,applicable,frames,median_ms_per_frame,rms_mm_1,"
      "rms_mm_10,rms_mm_30,rms_mm_end,max_edge_strain,max_penetration_mm,inside_share,"
      "nan_frames\n";
  const auto csv = [](double v, int digits) {
    return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : std::string();
  };
  for (const CaseResult& c : cases) {
    for (const MethodResult& r : c.methods) {
      s += fmt::format("{},{},{},{},{},{}", c.name, c.garment, c.motion, c.vertices, r.method,
                       r.applicable ? 1 : 0);
      if (!r.applicable) {
        s += ",,,,,,,,,,\n";
        continue;
      }
      s += fmt::format(",{},{}", r.frames, csv(r.median_ms, 3));
      for (const int f : {1, 10, 30}) {
        const auto it = std::find(c.compare_frames.begin(), c.compare_frames.end(), f);
        s += "," + (it == c.compare_frames.end()
                        ? std::string()
                        : csv(r.rms_mm[static_cast<size_t>(it - c.compare_frames.begin())], 3));
      }
      s += fmt::format(",{},{},{},{},{}\n", csv(r.rms_mm.back(), 3), csv(r.max_edge_strain, 5),
                       csv(1e3 * r.max_penetration, 3), csv(r.inside_share, 5), r.nan_frames);
    }
  }
  return s;
}

std::string compare_table(const std::vector<CaseResult>& cases) {
  std::string s;
  for (const CaseResult& c : cases) {
    s += fmt::format("{} ({} vertices, {} frames of {:.4g} s, motion {}{})\n", c.name, c.vertices,
                     c.frames, c.dt, c.motion, c.has_body ? "" : ", no body");
    size_t width = 8;  // the method column fits the longest name ("network:single_level")
    for (const MethodResult& r : c.methods) width = std::max(width, r.method.size());
    std::string head = fmt::format("  {:<{}} {:>9}", "method", width, "ms/frame");
    for (const int f : c.compare_frames) head += fmt::format(" {:>9}", fmt::format("rms@{}", f));
    head += fmt::format(" {:>9} {:>8} {:>8} {:>7} {:>4}\n", fmt::format("rms@{}", c.frames),
                        "strain", "pen mm", "inside", "NaN");
    s += head;
    for (const MethodResult& r : c.methods) {
      if (!r.applicable) {
        s += fmt::format("  {:<{}} not applicable\n", r.method, width);
        continue;
      }
      std::string line = fmt::format("  {:<{}} {:>9}", r.method, width, fixed(r.median_ms, 1));
      for (size_t i = 0; i < c.compare_frames.size(); ++i) {
        line += fmt::format(" {:>9}", fixed(r.rms_mm[i], 1));
      }
      line += fmt::format(" {:>9} {:>7}% {:>8} {:>6}% {:>4}\n", fixed(r.rms_mm.back(), 1),
                          fixed(100 * r.max_edge_strain, 1), fixed(1e3 * r.max_penetration, 1),
                          fixed(100 * r.inside_share, 2), r.nan_frames);
      s += line;
    }
    s += "\n";
  }
  s += "rms@k: RMS distance (mm) of the free vertices to the Newton rollout after k frames;\n"
       "strain: max |l/l_rest - 1| over edges and frames; pen: deepest vertex in the body;\n"
       "inside: share of vertex-frames inside the body; NaN: frames with non-finite vertices.\n";
  return s;
}

std::vector<PlotPanel> compare_plot(const std::vector<CaseResult>& cases) {
  std::vector<PlotPanel> panels;
  for (const CaseResult& c : cases) {
    // The error after 30 frames where the run has them, else at its end.
    size_t at = c.compare_frames.size();
    int frame = c.frames;
    for (size_t i = 0; i < c.compare_frames.size(); ++i) {
      if (c.compare_frames[i] == 30) at = i, frame = 30;
    }
    PlotPanel p;
    p.title = fmt::format("{} ({} v)", c.name, c.vertices);
    p.scatter = p.log_x = p.log_y = true;
    p.x_label = "ms per frame";
    p.y_label = fmt::format("RMS mm to Newton after {} frames", frame);
    for (const MethodResult& r : c.methods) {
      if (!r.applicable) continue;
      if (r.method == "newton") {
        p.x_marks.emplace_back(r.median_ms, "newton");  // the reference: error 0 by definition
        continue;
      }
      p.x.push_back(r.median_ms);
      p.y.push_back(r.rms_mm[at]);
      p.labels.push_back(r.method);
    }
    panels.push_back(std::move(p));
  }
  return panels;
}

std::vector<NetworkWeights> network_weights(const std::vector<std::string>& entries) {
  std::vector<NetworkWeights> out;
  for (const std::string& e : entries) {
    NetworkWeights w;
    const size_t eq = e.find('=');
    if (eq == std::string::npos) {
      w.path = e;
      w.label = std::filesystem::path(e).parent_path().filename().string();
    } else {
      w.label = e.substr(0, eq);
      w.path = e.substr(eq + 1);
    }
    if (w.path.empty()) throw Error(fmt::format("hood_peers --weights '{}': no model path", e));
    if (w.label.empty() && entries.size() > 1) {
      throw Error(fmt::format("hood_peers --weights '{}': no label (give LABEL=PATH)", e));
    }
    for (const NetworkWeights& o : out) {
      if (o.label == w.label) {
        throw Error(fmt::format(
            "hood_peers --weights: two models labelled '{}' ({} and {}); give LABEL=PATH", w.label,
            o.path, w.path));
      }
    }
    out.push_back(std::move(w));
  }
  if (out.size() == 1) out[0].label.clear();
  return out;
}

std::vector<std::pair<std::string, SceneConfig>> network_run_scenes(
    const SceneConfig& config, const std::vector<NetworkWeights>& weights,
    const std::vector<int>& refine_iterations, const std::string& base_dir, bool line_search) {
  std::vector<int> refine{0};
  for (int k : refine_iterations) {
    if (k < 1 || k > 100) {
      throw Error(fmt::format("hood_peers --refine-iterations: {} is not in [1, 100]", k));
    }
    refine.push_back(k);
  }
  // The scene on model w, before the variant's own keys.
  const auto on_model = [&](const NetworkWeights& w) {
    SceneConfig net = config;
    override_solver(net, "network", w.path, base_dir, "hood_peers --weights");
    return net;
  };
  std::vector<std::pair<std::string, SceneConfig>> out;
  for (int k : refine) {
    for (const NetworkWeights& w : weights) {
      SceneConfig net = on_model(w);
      net.network.refine_iterations = k;
      out.emplace_back(k == 0 ? w.label : fmt::format("{}+newton{}", w.label, k), std::move(net));
    }
  }
  if (line_search) {
    for (const NetworkWeights& w : weights) {
      SceneConfig net = on_model(w);
      net.network.line_search = true;
      out.emplace_back(w.label + "+ls", std::move(net));
    }
  }
  return out;
}

int run_peers_command(const PeersCommandOptions& options) {
  if (options.frames < 1) throw Error("hood_peers: --frames must be >= 1");
  const BlasRuntime blas = use_blas_threads(options.blas_threads, "hood_peers", std::cerr);
  CompareOptions co;
  co.frames = options.frames;
  co.methods = options.methods;
  co.bullet.substeps = options.bullet_substeps;
  co.mujoco.substeps = options.mujoco_substeps;
  co.mujoco.solver = options.mujoco_solver;
  co.dump_dir = options.dump_dir;
  co.log = &std::cerr;
  const std::vector<NetworkWeights> weights = network_weights(options.weights);
  std::vector<CaseResult> results;
  for (const std::string& spec : options.cases) {
    const auto [scene_path, motion] = parse_scene_case(spec);
    SceneConfig config = SceneConfig::load(scene_path);
    config.solver = "newton";
    config.rest.enabled = false;  // the reference steps every frame
    const SceneModel model = SceneModel::build(config);
    std::vector<std::unique_ptr<SceneModel>> networks;
    co.networks.clear();
    if (std::find(options.methods.begin(), options.methods.end(), "network") !=
        options.methods.end()) {
      for (const auto& [label, net] :
           network_run_scenes(config, weights, options.refine_iterations,
                              std::filesystem::current_path().string(), options.line_search)) {
        networks.push_back(std::make_unique<SceneModel>(SceneModel::build(net)));
        co.networks.push_back({label, networks.back().get()});
      }
    }
    SceneMotion inputs(model, motion);
    const int available = inputs.motion().num_frames();
    const int n = std::min(options.frames, std::max(1, available - 1));
    std::vector<BodyFrame> frames(static_cast<size_t>(n + 1));
    frames[0] = rest_frame(model);
    for (int k = 1; k <= n; ++k) {
      inputs.body_at(k * config.dt, frames[static_cast<size_t>(k)]);
    }
    for (size_t g = 0; g < model.garments.size(); ++g) {
      CaseResult c = compare_case(model, static_cast<int>(g), frames, co);
      c.motion = inputs.motion().name;
      c.name = config.name + (motion.empty() ? "" : "@" + inputs.motion().name);
      if (model.garments.size() > 1) c.name += "/" + c.garment;
      results.push_back(std::move(c));
    }
  }
  const std::string table = compare_table(results);
  std::cout << table;
  if (!options.output.empty()) {
    const auto write = [&](const std::string& ext, const std::string& text) {
      report::write_output(options.output, ext, text, "hood_peers");
    };
    write(".json", compare_json(results, options.command, options.machine, to_json(blas)));
    write(".csv", compare_csv(results));
    write(".txt",
          fmt::format("$ {}\n# {}\n# {}\n\n", options.command, options.machine, describe(blas)) +
              table);
    write_plot_png(options.output + ".png", compare_plot(results), 3, 460, 300);
  }
  return 0;
}

}  // namespace hood_cloth::peers
