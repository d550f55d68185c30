// bench_corrections: what the network step's corrections cost (solver.strain_limit and
// solver.lift_out_of_body, correct_network_step() in sim/simulator.h). For each default garment on
// its scene's own motion, with the shipped model (models/default) on one engine thread:
//   step/GARMENT/VARIANT   the whole Simulator::step (prediction, integration, corrections,
//                          reports, and the scene's network guard: the steps it rejects are
//                          Newton's, counted as fallback_share), VARIANT plain, limit
//                          (strain_limit 0.2), lift, limit+lift;
//   correct/GARMENT        correct_network_step() alone, both corrections on, applied to each
//                          published step of the plain rollout (its counters: edges over the
//                          bound and vertices lifted per step; the plain rollout stretches more
//                          than a corrected one, and the limit pulls some vertices into the
//                          body that the lift then moves out, so this is more work than the
//                          corrections do in their own rollout).
// Each iteration is one step of the motion; 300 of them after 10 untimed ones, most of a scene's
// motion (the rollout restarts from rest after its last frame).
//   bench_corrections --benchmark_filter=skirt
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "hood_cloth/physics/blas_runtime.h"
#include "hood_cloth/ros/scene_motion.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

const std::vector<std::string> kGarments{"skirt", "tube_top", "cape", "towel"};
const std::string kWeights = HOOD_SOURCE_DIR "/models/default/model.safetensors";
constexpr double kStrainLimit = 0.2;  // hood_eval's and hood_stress's default bound
constexpr int kSteps = 300;           // timed steps per case

// A garment's scene on the network solver with the given corrections, its motion and a rollout
// that advances one motion frame per step() and starts over from rest after the last.
struct Rollout {
  SceneModel model;
  std::unique_ptr<SceneMotion> motion;
  std::unique_ptr<Simulator> sim;
  SceneState state;
  BodyFrame next;
  int frame = 0;

  Rollout(const std::string& garment, bool limit, bool lift) {
    SceneConfig config = SceneConfig::load(HOOD_SOURCE_DIR "/config/scenes/" + garment + ".yaml");
    override_solver(config, "network", kWeights, HOOD_SOURCE_DIR, "bench_corrections");
    config.network.threads = 1;
    config.network.strain_limit = limit ? kStrainLimit : 0.0;
    config.network.lift_out_of_body = lift;
    config.validate();
    model = SceneModel::build(config);
    motion = std::make_unique<SceneMotion>(model);
    sim = std::make_unique<Simulator>(model);
    restart();
  }
  void restart() {
    sim->reset(state);
    frame = 0;
  }
  // One step to the next motion frame.
  void step() {
    const auto& times = motion->motion().times;
    if (++frame >= static_cast<int>(times.size())) {
      restart();
      frame = 1;
    }
    motion->body_at(times[static_cast<size_t>(frame)], next);
    sim->step(state, next);
  }
};

void run_step(benchmark::State& bench, const std::string& garment, bool limit, bool lift) {
  Rollout r(garment, limit, lift);
  for (int i = 0; i < 10; ++i) r.step();  // the engine's workspace grown, the cloth moving
  long limited = 0, lifted = 0, fallbacks = 0;
  for (auto _ : bench) {
    r.step();
    limited += r.state.last_reports[0].strain_limited_edges;
    lifted += r.state.last_reports[0].free_lifted;
    fallbacks += r.state.last_reports[0].fallback ? 1 : 0;
  }
  const double n = static_cast<double>(bench.iterations());
  bench.counters["fallback_share"] = static_cast<double>(fallbacks) / n;
  bench.counters["limited_edges"] = static_cast<double>(limited) / n;
  bench.counters["lifted_vertices"] = static_cast<double>(lifted) / n;
  bench.counters["vertices"] = r.model.garments[0].cloth.num_vertices();
}

void run_correct(benchmark::State& bench, const std::string& garment) {
  Rollout r(garment, false, false);  // the plain rollout: the predictions as the network makes them
  NetworkSolverConfig both = r.model.config.network;
  both.strain_limit = kStrainLimit;
  both.lift_out_of_body = true;
  const ClothModel& cloth = r.model.garments[0].cloth;
  Points x;
  GarmentStepReport report;
  long limited = 0, lifted = 0;
  for (int i = 0; i < 10; ++i) r.step();
  for (auto _ : bench) {
    r.step();
    x = r.state.x_curr[0];  // same size every step: no allocation after the first
    report.strain_limited_edges = report.free_lifted = 0;
    const auto start = std::chrono::steady_clock::now();
    correct_network_step(cloth, both, r.model.config.physics, r.sim->body_bvh(), x, &report);
    bench.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    limited += report.strain_limited_edges;
    lifted += report.free_lifted;
  }
  const double n = static_cast<double>(bench.iterations());
  bench.counters["limited_edges"] = static_cast<double>(limited) / n;
  bench.counters["lifted_vertices"] = static_cast<double>(lifted) / n;
  bench.counters["vertices"] = cloth.num_vertices();
}

void register_benchmarks() {
  struct Variant {
    const char* name;
    bool limit, lift;
  };
  const std::vector<Variant> variants{{"plain", false, false},
                                      {"limit", true, false},
                                      {"lift", false, true},
                                      {"limit+lift", true, true}};
  for (const std::string& g : kGarments) {
    for (const Variant& v : variants) {
      benchmark::RegisterBenchmark(fmt::format("step/{}/{}", g, v.name).c_str(),
                                   [g, v](benchmark::State& s) { run_step(s, g, v.limit, v.lift); })
          ->Unit(benchmark::kMillisecond)
          ->Iterations(kSteps)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(fmt::format("correct/{}", g).c_str(),
                                 [g](benchmark::State& s) { run_correct(s, g); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(kSteps)
        ->UseManualTime();
  }
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  // One BLAS thread: the engine's own pool is the one being timed.
  hood_cloth::use_blas_threads(1, "bench_corrections", std::cerr);
  hood_cloth::register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
