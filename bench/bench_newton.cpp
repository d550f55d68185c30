// bench_newton: time per step and Newton iterations of the reference solver, for the default
// garments on the walking mannequin and for square grids pinned at two corners, with the scaling
// exponent of ms/step against vertices fitted on the grids (log-log least squares). Prints a
// table and writes the same figures as JSON.
//
// The garments are posed from the motions in code (assets::make_default_motions, the gripper
// motion for the towel), not from the bags, which only the ROS layer reads; the scenes' bags
// hold the same motions.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <numeric>
#include <string>
#include <vector>

#include "../test/common/grid_mesh.h"
#include "hood_cloth/assets/default_scene.h"
#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/sim/scene_config.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  double one = 0, five = 0, fifteen = 0;
  if (!(in >> one >> five >> fifteen)) return "unknown";
  return fmt::format("{:.2f} {:.2f} {:.2f}", one, five, fifteen);
}

std::string env_or(const char* name, const char* fallback) {
  const char* value = std::getenv(name);
  return value != nullptr ? value : fallback;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// What one case measured over its timed steps.
struct CaseResult {
  std::string name;
  std::string kind;  // "garment" or "grid"
  int vertices = 0;
  int steps = 0;
  std::vector<double> wall_ms, cpu_ms, solve_ms;
  std::vector<int> iterations, projected, factorizations;
  int unconverged = 0;
  double worst_relative_residual = 0;

  static double mean(const std::vector<int>& v) {
    return v.empty() ? 0.0
                     : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  }
  void add(double wall, double cpu, const NewtonReport& r) {
    wall_ms.push_back(1e3 * wall);
    cpu_ms.push_back(1e3 * cpu);
    solve_ms.push_back(1e3 * r.seconds);
    iterations.push_back(r.iterations);
    projected.push_back(r.projected_iterations);
    factorizations.push_back(r.factorizations);
    if (!r.converged) ++unconverged;
    if (r.initial_gradient_norm > 0) {
      worst_relative_residual =
          std::max(worst_relative_residual, r.gradient_norm / r.initial_gradient_norm);
    }
    ++steps;
  }
};

void print_step(const CaseResult& c, int step, const NewtonReport& r, double wall) {
  fmt::print(
      "  {} step {}: {:.1f} ms, {} iterations ({} projected, {} factorizations, {} shifts), |g| "
      "{:.3g} -> {:.3g}{}\n",
      c.name, step, 1e3 * wall, r.iterations, r.projected_iterations, r.factorizations,
      r.hessian_shifts, r.initial_gradient_norm, r.gradient_norm,
      r.converged ? "" : " NOT CONVERGED");
}

// Body (and gripper) frame of a scene at motion time t.
class SceneDriver {
 public:
  explicit SceneDriver(const SceneModel& model) : model_(model) {
    for (const auto& m : assets::make_default_motions()) {
      if (m.name == "walk_in_place") walk_ = m;
    }
    if (walk_.num_frames() == 0) throw Error("bench_newton: no walk_in_place motion");
    if (model.body) {
      // The motion's columns are in Mannequin::joints order; the body's in URDF order.
      for (const auto& j : model.body->joints()) {
        const auto it = std::find(walk_.joint_names.begin(), walk_.joint_names.end(), j.name);
        if (it == walk_.joint_names.end()) {
          throw Error(
              fmt::format("bench_newton: body joint '{}' is not in the walk motion", j.name));
        }
        columns_.push_back(static_cast<int>(it - walk_.joint_names.begin()));
      }
    }
    grippers_ = assets::make_gripper_motion();
    for (const auto& f : model.config.frames) {
      const auto it = std::find(grippers_.frame_names.begin(), grippers_.frame_names.end(), f.name);
      if (it == grippers_.frame_names.end()) {
        throw Error(fmt::format("bench_newton: scene frame '{}' has no motion", f.name));
      }
      frame_tracks_.push_back(static_cast<int>(it - grippers_.frame_names.begin()));
    }
  }

  void frame_at(double t, BodyFrame& out) {
    std::vector<Isometry> external;
    for (int track : frame_tracks_) external.push_back(sample_frame(grippers_, track, t));
    if (model_.body) {
      sample_motion(walk_, t, q_motion_, root_);
      q_.resize(static_cast<Eigen::Index>(columns_.size()));
      for (size_t j = 0; j < columns_.size(); ++j) {
        q_[static_cast<Eigen::Index>(j)] = q_motion_[columns_[j]];
      }
      pose_body_frame(model_, q_, root_, external, t, out);
    } else {
      pose_body_frame(model_, Eigen::VectorXd(), Isometry::Identity(), external, t, out);
    }
  }

 private:
  const SceneModel& model_;
  JointMotion walk_;
  FrameMotion grippers_;
  std::vector<int> columns_, frame_tracks_;
  Eigen::VectorXd q_motion_, q_;
  Isometry root_ = Isometry::Identity();
};

// The scene's solver settings, with the back end and thread count under test.
struct Backend {
  NewtonLinearSolver linear_solver = NewtonLinearSolver::kCholmod;
  int threads = 1;
};

CaseResult run_garment(const std::string& repo, const std::string& garment, int warmup, int steps,
                       const Backend& backend, bool verbose) {
  SceneConfig config = SceneConfig::load(repo + "/config/scenes/" + garment + ".yaml");
  config.newton.linear_solver = backend.linear_solver;
  config.newton.threads = backend.threads;
  const SceneModel model = SceneModel::build(config);
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  SceneDriver driver(model);
  CaseResult result;
  result.name = garment;
  result.kind = "garment";
  for (const auto& g : model.garments) result.vertices += g.cloth.num_vertices();
  BodyFrame next;
  for (int i = 0; i < warmup + steps; ++i) {
    driver.frame_at(static_cast<double>(i + 1) * config.dt, next);
    const auto wall0 = Clock::now();
    const double cpu0 = cpu_seconds();
    sim.step(state, next);
    const double cpu = cpu_seconds() - cpu0;
    const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
    const NewtonReport& r = state.last_reports.front().newton;
    if (verbose) print_step(result, i, r, wall);
    if (i >= warmup) result.add(wall, cpu, r);
  }
  return result;
}

// Flat side x side grid with `spacing` between vertices in the plane z = 0, diagonals
// alternating (no preferred shear direction).
TriMesh square_grid(int side, double spacing) {
  TriMesh m;
  m.vertices = testing::grid_vertices(side, side, spacing);
  m.faces = testing::alternating_grid_faces(side, side);
  return m;
}

CaseResult run_grid(int side, double spacing, int warmup, int steps, const Backend& backend,
                    double dt, bool verbose) {
  NewtonOptions options;  // the scenes' settings: max 50 iterations, |g| <= 1e-6 |g_0|
  options.linear_solver = backend.linear_solver;
  options.threads = backend.threads;
  const TriMesh rest = square_grid(side, spacing);
  const int n = side * side;
  // Two corners of one edge: the cloth swings down from them like a banner.
  const ClothModel cloth =
      ClothModel::build(rest, Material{}, {n - side, n - 1}, fmt::format("grid {}", side));
  const PhysicsParams params;
  IncrementalPotential potential(cloth, params);
  NewtonSolver solver(options);
  Points x_prev = rest.vertices, x_curr = rest.vertices, x_next;
  CaseResult result;
  result.name = fmt::format("grid {}x{}", side, side);
  result.kind = "grid";
  result.vertices = n;
  for (int i = 0; i < warmup + steps; ++i) {
    const auto wall0 = Clock::now();
    const double cpu0 = cpu_seconds();
    StepInputs in;
    in.x_prev = &x_prev;
    in.x_curr = &x_curr;
    in.dt = dt;
    potential.prepare(in);
    x_next = 2.0 * x_curr - x_prev;
    const NewtonReport r = solver.solve(potential, in, x_next);
    x_prev.swap(x_curr);
    x_curr.swap(x_next);
    const double cpu = cpu_seconds() - cpu0;
    const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
    if (verbose) print_step(result, i, r, wall);
    if (i >= warmup) result.add(wall, cpu, r);
  }
  return result;
}

// Least-squares slope of log(ms) against log(vertices).
double fit_exponent(const std::vector<CaseResult>& cases) {
  std::vector<double> lx, ly;
  for (const auto& c : cases) {
    if (c.kind != "grid" || c.steps == 0) continue;
    lx.push_back(std::log(static_cast<double>(c.vertices)));
    ly.push_back(std::log(median(c.wall_ms)));
  }
  if (lx.size() < 2) return std::nan("");
  const double n = static_cast<double>(lx.size());
  const double mx = std::accumulate(lx.begin(), lx.end(), 0.0) / n;
  const double my = std::accumulate(ly.begin(), ly.end(), 0.0) / n;
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < lx.size(); ++i) {
    sxy += (lx[i] - mx) * (ly[i] - my);
    sxx += (lx[i] - mx) * (lx[i] - mx);
  }
  return sxy / sxx;
}

int run(int argc, char** argv) {
  std::string repo = ".";
  std::vector<std::string> garments = {"skirt", "tube_top", "cape", "towel"};
  std::vector<int> sides = {32, 64, 128, 256};
  int warmup = 5, steps = 10, grid_warmup = 1, grid_steps = 5;
  double spacing = 0.01, grid_dt = 1.0 / 30.0, budget_s = 540.0;
  std::string linear_solver = "cholmod", json_path = "bench_newton.json";
  int threads = 1;
  bool verbose = false;

  CLI::App app{"Time per step and Newton iterations of the reference solver (see bench/README)."};
  app.add_option("--repo", repo, "hood_cloth source folder (config/scenes/ under it)");
  app.add_option("--garments", garments, "default garments to run (scene names)");
  app.add_option("--grid-sides", sides, "square grids: vertices per side");
  app.add_option("--warmup", warmup, "garments: walk frames stepped before timing");
  app.add_option("--steps", steps, "garments: timed steps");
  app.add_option("--grid-warmup", grid_warmup, "grids: steps before timing");
  app.add_option("--grid-steps", grid_steps, "grids: timed steps (fewer when the budget is short)");
  app.add_option("--spacing", spacing, "grids: vertex spacing (m)");
  app.add_option("--budget", budget_s, "seconds; grids that would not fit get fewer steps or none");
  app.add_option("--linear-solver", linear_solver, "cholmod or ldlt")
      ->check(CLI::IsMember({"cholmod", "ldlt"}));
  app.add_option("--threads", threads, "threads of the Hessian assembly")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "JSON file to write");
  app.add_flag("-v,--verbose", verbose, "print every step");
  CLI11_PARSE(app, argc, argv);

  Backend backend;
  backend.linear_solver =
      linear_solver == "ldlt" ? NewtonLinearSolver::kSimplicialLDLT : NewtonLinearSolver::kCholmod;
  backend.threads = threads;
  const std::string load_before = load_average();
  const auto start = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  std::vector<CaseResult> cases;
  std::vector<std::string> notes;
  for (const auto& g : garments) {
    cases.push_back(run_garment(repo, g, warmup, steps, backend, verbose));
  }
  double last_ms = 0;
  int last_n = 0;
  for (int side : sides) {
    const int n = side * side;
    int run_steps = grid_steps, run_warmup = grid_warmup;
    if (last_n > 0) {
      // Predict from the previous grid with an exponent of 1.5 (pessimistic for 2D meshes).
      const double predicted_s = 1e-3 * last_ms * std::pow(static_cast<double>(n) / last_n, 1.5);
      const double left = budget_s - elapsed();
      const int affordable = static_cast<int>(left / predicted_s) - run_warmup;
      if (affordable < 1 && left / predicted_s >= 1.0) {
        run_warmup = 0;
        run_steps = 1;
      } else if (affordable < 1) {
        notes.push_back(fmt::format("grid {}x{} skipped: predicted {:.0f} s/step, {:.0f} s left",
                                    side, side, predicted_s, left));
        continue;
      } else {
        run_steps = std::min(run_steps, affordable);
      }
      if (run_steps < grid_steps) {
        notes.push_back(fmt::format("grid {}x{}: {} timed steps (budget)", side, side, run_steps));
      }
    }
    cases.push_back(run_grid(side, spacing, run_warmup, run_steps, backend, grid_dt, verbose));
    last_ms = median(cases.back().wall_ms);
    last_n = n;
  }
  const double exponent = fit_exponent(cases);
  const std::string load_after = load_average();

  const std::string blas_threads = env_or("OPENBLAS_NUM_THREADS", "unset");
  const std::string omp_threads = env_or("OMP_NUM_THREADS", "unset");
  fmt::print(
      "\nbench_newton: linear solver {}, assembly threads {}, OPENBLAS_NUM_THREADS {}, "
      "OMP_NUM_THREADS {}; {} s total; load average {} (before), {} (after)\n",
      linear_solver, threads, blas_threads, omp_threads, static_cast<int>(elapsed()), load_before,
      load_after);
  fmt::print("{:<14} {:>7} {:>6} {:>10} {:>10} {:>10} {:>7} {:>7} {:>7} {:>7}\n", "case", "verts",
             "steps", "ms/step", "cpu ms", "solve ms", "iters", "proj", "factor", "unconv");
  nlohmann::json j;
  j["linear_solver"] = linear_solver;
  j["assembly_threads"] = threads;
  j["OPENBLAS_NUM_THREADS"] = blas_threads;
  j["OMP_NUM_THREADS"] = omp_threads;
  j["load_average_before"] = load_before;
  j["load_average_after"] = load_after;
  j["total_seconds"] = elapsed();
  j["garment_warmup_frames"] = warmup;
  j["grid_spacing_m"] = spacing;
  j["grid_dt_s"] = grid_dt;
  for (const auto& c : cases) {
    fmt::print(
        "{:<14} {:>7} {:>6} {:>10.1f} {:>10.1f} {:>10.1f} {:>7.1f} {:>7.1f} {:>7.1f} {:>7}\n",
        c.name, c.vertices, c.steps, median(c.wall_ms), median(c.cpu_ms), median(c.solve_ms),
        CaseResult::mean(c.iterations), CaseResult::mean(c.projected),
        CaseResult::mean(c.factorizations), c.unconverged);
    j["cases"].push_back({{"name", c.name},
                          {"kind", c.kind},
                          {"vertices", c.vertices},
                          {"steps", c.steps},
                          {"median_ms_per_step", median(c.wall_ms)},
                          {"median_cpu_ms_per_step", median(c.cpu_ms)},
                          {"median_solve_ms", median(c.solve_ms)},
                          {"mean_iterations", CaseResult::mean(c.iterations)},
                          {"mean_projected_iterations", CaseResult::mean(c.projected)},
                          {"mean_factorizations", CaseResult::mean(c.factorizations)},
                          {"unconverged_steps", c.unconverged},
                          {"worst_relative_residual", c.worst_relative_residual},
                          {"ms_per_step", c.wall_ms}});
  }
  for (const auto& note : notes) fmt::print("note: {}\n", note);
  fmt::print("scaling exponent (grids, ms/step ~ vertices^k): k = {:.2f}\n", exponent);
  j["grid_scaling_exponent"] = std::isfinite(exponent) ? nlohmann::json(exponent) : nullptr;
  j["notes"] = notes;
  std::ofstream out(json_path);
  if (!out) throw Error(fmt::format("bench_newton: cannot write {}", json_path));
  out << j.dump(2) << "\n";
  fmt::print("wrote {}\n", json_path);
  return 0;
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  try {
    return hood_cloth::run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "bench_newton: " << e.what() << "\n";
    return 1;
  }
}
