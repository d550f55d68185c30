#include "hood_cloth/ros/offline_sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "hood_cloth/model/engine.h"
#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/ros/scene_motion.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/sim/steps_csv.h"

namespace hood_cloth {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

void print_progress(int done, int total, double elapsed) {
  const int width = 30;
  const int filled = total > 0 ? width * done / total : width;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total - done) / rate : 0.0;
  std::fprintf(stderr, "\r[%s%s] %d/%d frames  %.1f frames/s  ETA %.0f s ",
               std::string(static_cast<size_t>(filled), '=').c_str(),
               std::string(static_cast<size_t>(width - filled), ' ').c_str(), done, total, rate,
               eta);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// Running statistics of one garment over the run.
struct GarmentStats {
  long steps = 0, nan_steps = 0, unconverged = 0;
  long fallback_steps = 0, asleep_steps = 0;  // network steps Newton replaced; rest switch
  double iterations = 0, max_iterations = 0, seconds = 0;
  double max_penetration = 0, max_free_penetration = 0, worst_relative_residual = 0;
  double max_stretch = 0, max_compression = 0;  // max |l/l_rest - 1| is the larger of the two
  double energy = 0, gradient_norm = 0;         // sums over the steps that report them (J, J/m)
  long energy_steps = 0;                        // those steps (solver.report_energy)
  long refresh_steps = 0, contacts_added = 0;   // Newton's contact refresh (contact_rounds)
  long pin_lift_steps = 0;                      // steps with a pin target lifted out of the body
  long free_lift_steps = 0;                     // network steps with free vertices lifted out
  long strain_limit_steps = 0;                  // network steps with edges shortened to the bound
  double max_stretch_before_limit = 0;          // the largest stretch those steps predicted
  long substep_steps = 0, max_substeps = 1;     // Newton steps solved in substeps
  double max_pin_lift = 0;                      // m
  void add(const GarmentStepReport& r) {
    if (r.energy_reported) {
      energy += r.newton.energy.total();
      gradient_norm += r.newton.gradient_norm;
      ++energy_steps;
    }
    ++steps;
    nan_steps += r.finite ? 0 : 1;
    fallback_steps += r.fallback ? 1 : 0;
    asleep_steps += r.asleep ? 1 : 0;
    unconverged += r.newton.converged ? 0 : 1;
    refresh_steps += r.newton.contact_rounds > 0 ? 1 : 0;
    contacts_added += r.newton.contacts_added;
    pin_lift_steps += r.pins_lifted > 0 ? 1 : 0;
    free_lift_steps += r.free_lifted > 0 ? 1 : 0;
    strain_limit_steps += r.strain_limited_edges > 0 ? 1 : 0;
    max_stretch_before_limit = std::max(max_stretch_before_limit, r.stretch_before_limit);
    substep_steps += r.substeps > 1 ? 1 : 0;
    max_substeps = std::max<long>(max_substeps, r.substeps);
    max_pin_lift = std::max(max_pin_lift, r.max_pin_lift);
    iterations += r.newton.iterations;
    max_iterations = std::max(max_iterations, double(r.newton.iterations));
    seconds += r.newton.seconds;
    max_penetration = std::max(max_penetration, r.max_penetration);
    max_free_penetration = std::max(max_free_penetration, r.max_free_penetration);
    max_stretch = std::max(max_stretch, r.max_edge_stretch);
    max_compression = std::max(max_compression, r.max_edge_compression);
    if (r.newton.initial_gradient_norm > 0) {
      worst_relative_residual = std::max(worst_relative_residual,
                                         r.newton.gradient_norm / r.newton.initial_gradient_norm);
    }
  }
};

}  // namespace

int run_offline_simulation(const OfflineSimOptions& options) {
  const auto t_start = Clock::now();
  SceneConfig config = SceneConfig::load(options.scene);
  if (!options.solver.empty() || !options.weights.empty()) {
    override_solver(config, options.solver, options.weights, fs::current_path().string(),
                    "hood_sim --solver/--weights");
  }
  const SceneModel model = SceneModel::build(config);
  const bool network = config.solver == "network";

  // What drives the scene: the body motion, the frames' /tf, or the mesh sequence's timing.
  SceneMotion inputs(model, options.motion, options.frames_motion);
  const JointMotion& motion = inputs.motion();
  const std::string& motion_path = inputs.motion_path();
  int total = motion.num_frames();
  if (options.max_frames > 0) total = std::min(total, options.max_frames);

  Simulator sim(model);
  SceneState state, previous;
  sim.reset(state);
  previous = state;
  std::vector<GarmentStats> stats(model.garments.size());
  GarmentBagWriter writer(options.output, config.body.world_frame);

  BodyFrame next;
  const auto body_at = [&](double t, BodyFrame& out) { inputs.body_at(t, out); };

  // Written beside its name and renamed when complete, like the bag and the summary.
  std::optional<StepsCsv> steps_csv;
  if (!options.steps_csv.empty()) steps_csv.emplace(model, options.steps_csv);

  // Steps are taken at the scene's dt; each input frame is answered with the state at its own
  // time, interpolated between the two steps around it when the rates differ.
  const double dt = config.dt;
  Points x, v;
  for (int i = 0; i < total; ++i) {
    if (options.stop && *options.stop) {
      // The writer's destructor removes the partial bag; nothing earlier is touched.
      if (steps_csv) steps_csv->discard();
      if (options.progress) std::fprintf(stderr, "\n");
      fmt::print(stderr, "stopped after {} of {} input frames: {} left as it was\n", i, total,
                 options.output);
      return kOfflineSimInterrupted;
    }
    const double t_in = motion.times[static_cast<size_t>(i)];
    while (state.time + 1e-9 < t_in) {
      previous = state;
      body_at(state.time + dt, next);
      next.time = state.time + dt;
      sim.step(state, next);
      for (size_t g = 0; g < stats.size(); ++g) stats[g].add(state.last_reports[g]);
      if (steps_csv) steps_csv->write(sim, state);
    }
    const double span = state.time - previous.time;
    const double w = span > 0 ? std::clamp((t_in - previous.time) / span, 0.0, 1.0) : 1.0;
    for (size_t g = 0; g < model.garments.size(); ++g) {
      x = (1 - w) * previous.x_curr[g] + w * state.x_curr[g];
      v = (state.x_curr[g] - state.x_prev[g]) / dt;
      writer.write(motion.start_stamp + t_in, model.garments[g].name, x, v,
                   model.garments[g].cloth.faces);
    }
    if (options.progress) {
      print_progress(i + 1, total, std::chrono::duration<double>(Clock::now() - t_start).count());
    }
  }
  writer.close();
  if (steps_csv) steps_csv->finish();
  const double wall = std::chrono::duration<double>(Clock::now() - t_start).count();

  nlohmann::json summary;
  summary["scene"] = config.path;
  summary["motion"] = motion_path;
  summary["output"] = options.output;
  summary["solver"] = config.solver;
  if (network) {
    summary["weights"] = config.network.weights;
    // What ran, which differs from solver.precision where the CPU has no AVX512_BF16.
    summary["engine_kernels"] = describe_kernels(sim.engine()->stats());
  }
  summary["dt"] = dt;
  summary["input_frames"] = total;
  summary["steps"] = state.frame;
  summary["wall_seconds"] = wall;
  int failures = 0;
  const int refine = network ? config.network.refine_iterations : 0;
  if (network) {
    summary["refine_iterations"] = refine;
    summary["line_search"] = config.network.line_search;
    summary["smoothing_iterations"] = config.network.smoothing_iterations;
    summary["lift_out_of_body"] = config.network.lift_out_of_body;
    summary["strain_limit"] = config.network.strain_limit;  // 0: off
    const std::string corrections = config.network.describe_step_corrections();
    fmt::print(
        "solver network: {} ({} engine thread(s), {} kernels{}{}); ms/step is the batch's "
        "prediction{}{}\n",
        config.network.weights, config.network.threads, describe_kernels(sim.engine()->stats()),
        corrections.empty() ? "" : ", ", corrections,
        config.network.line_search || config.network.smoothing_iterations > 0 ||
                config.network.strain_limit > 0 || config.network.lift_out_of_body
            ? " and the garment's corrections"
            : "",
        refine > 0 ? " and the garment's refinement" : "");
  } else {
    fmt::print("solver newton\n");
  }
  fmt::print("{:<12} {:>6} {:>6} {:>6} {:>10} {:>9} {:>8} {:>8} {:>5} {:>11}\n", "garment", "verts",
             "steps", "iters", "ms/step", "max pen", "stretch", "compress", "NaN", "energy J");
  for (size_t g = 0; g < stats.size(); ++g) {
    const auto& s = stats[g];
    const auto& name = model.garments[g].name;
    const double mean_iters = s.steps ? s.iterations / s.steps : 0.0;
    const double ms = s.steps ? 1e3 * s.seconds / s.steps : 0.0;
    // null when no step computed it (solver.report_energy off)
    const nlohmann::json mean_energy =
        s.energy_steps ? nlohmann::json(s.energy / s.energy_steps) : nlohmann::json();
    auto& out = summary["garments"][name];
    out = {{"vertices", model.garments[g].cloth.num_vertices()},
           {"steps", s.steps},
           {"mean_step_ms", ms},
           {"mean_energy_j", mean_energy},
           {"max_penetration_m", s.max_penetration},
           // the free vertices' (a pinned vertex inside the body is its pin target's doing)
           {"max_free_penetration_m", s.max_free_penetration},
           {"max_edge_strain", std::max(s.max_stretch, s.max_compression)},
           {"max_edge_stretch", s.max_stretch},
           {"max_edge_compression", s.max_compression},
           {"nan_steps", s.nan_steps},
           {"asleep_steps", s.asleep_steps},
           // Pin targets the rigid offset put inside the body, lifted out (outside_body).
           {"pin_lift_steps", s.pin_lift_steps},
           {"max_pin_lift_mm", 1e3 * s.max_pin_lift}};
    if (network) {
      // The batch's prediction time (shared by the garments), and how far the predictions are
      // from the implicit step's optimum (the potential's gradient over the free DOFs).
      out["mean_gradient_norm"] = s.energy_steps ? nlohmann::json(s.gradient_norm / s.energy_steps)
                                                 : nlohmann::json();  // report_energy off
      out["fallback_steps"] = s.fallback_steps;  // replaced by Newton (scene key fallback)
      // Free vertices the step left inside the body, lifted out (solver.lift_out_of_body).
      out["free_lift_steps"] = s.free_lift_steps;
      // Steps with edges stretched past solver.strain_limit, shortened to it, and the largest
      // stretch (l/l_rest - 1) the network predicted in them.
      out["strain_limit_steps"] = s.strain_limit_steps;
      out["max_stretch_before_limit"] = s.max_stretch_before_limit;
      if (refine > 0)
        out["mean_newton_iterations"] = mean_iters;  // the refinement's and fallback's
    } else {
      out["mean_newton_iterations"] = mean_iters;
      out["max_newton_iterations"] = s.max_iterations;
      out["unconverged_steps"] = s.unconverged;
      out["worst_relative_residual"] = s.worst_relative_residual;
      // Steps whose solution was inside a body face it had no contact with (solver key
      // contact_rounds), and the contacts added for them.
      out["contact_refresh_steps"] = s.refresh_steps;
      out["contacts_added"] = s.contacts_added;
      // Steps whose motion was too fast for one implicit step (solver.substep_strain).
      out["substep_steps"] = s.substep_steps;
      out["max_substeps"] = s.max_substeps;
    }
    fmt::print(
        "{:<12} {:>6} {:>6} {:>6} {:>10.1f} {:>7.2f}mm {:>7.1f}% {:>7.1f}% {:>5} {:>11.4g}\n", name,
        model.garments[g].cloth.num_vertices(), s.steps,
        network && refine == 0 ? std::string("-") : fmt::format("{:.1f}", mean_iters), ms,
        1e3 * s.max_penetration, 100 * s.max_stretch, 100 * s.max_compression, s.nan_steps,
        s.energy_steps ? s.energy / s.energy_steps : std::nan(""));
    failures += s.nan_steps > 0;
    if (network && s.fallback_steps > 0) {
      fmt::print("{:<12} {} of {} network steps rejected and replaced by Newton's (fallback)\n", "",
                 s.fallback_steps, s.steps);
    }
    if (s.asleep_steps > 0) {
      fmt::print("{:<12} {} of {} steps asleep (rest switch)\n", "", s.asleep_steps, s.steps);
    }
    if (network && s.strain_limit_steps > 0) {
      fmt::print("{:<12} {} of {} network steps strain-limited (up to {:.1f}% before)\n", "",
                 s.strain_limit_steps, s.steps, 100 * s.max_stretch_before_limit);
    }
    if (network && s.free_lift_steps > 0) {
      fmt::print("{:<12} {} of {} network steps with free vertices lifted out of the body\n", "",
                 s.free_lift_steps, s.steps);
    }
  }
  if (!options.summary.empty()) {
    const std::string tmp = options.summary + ".partial";
    if (fs::path(options.summary).has_parent_path())
      fs::create_directories(fs::path(options.summary).parent_path());
    std::ofstream(tmp) << summary.dump(2) << "\n";
    fs::rename(tmp, options.summary);
  }
  fmt::print("wrote {} ({} garment messages for {} input frames){}{}, {:.1f} s\n", options.output,
             writer.messages(), total, options.summary.empty() ? "" : " and ", options.summary,
             wall);
  return failures ? 2 : 0;
}

}  // namespace hood_cloth
