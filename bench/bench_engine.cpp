// bench_engine: ms per frame of the float32 inference engine (model/engine.h), libtorch's
// NetworkPredictor and the Newton reference on the same inputs: the default garments (one step's
// input at frame 20 of the first training motion, body included) and square grids of 1k, 2k, 4k,
// 16k and 64k vertices (no body), on a random HOOD-sized network (latent 128, 2 hidden layers,
// HOOD's 15-step schedule). The network times include graph building and normalisation. Also,
// in the same run: the machine's sgemm rate (libtorch's mm, the OpenBLAS it links), the engine's
// achieved GFLOP/s, its workspace and the process's peak memory, the scaling exponent of the
// engine on the grids, and the rest switch: a still scene against a moving one. Pick cases with
// --benchmark_filter, e.g.
//   bench_engine --benchmark_filter=skirt --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../test/common/grid_mesh.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/model/engine.h"
#include "hood_cloth/physics/blas_runtime.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/train/network.h"
#include "hood_cloth/train/torch_runtime.h"
#include "hood_cloth/train/training_data.h"

namespace hood_cloth {
namespace {

const std::vector<std::string> kGarments{"cape", "skirt", "towel", "tube_top"};
const std::vector<int> kGridSides{32, 45, 64, 128, 256};  // 1k, 2k, 4k, 16k, 64k vertices

// Flat side x side grid, 1 cm spacing, pinned at the two corners of one edge, swinging down.
struct GridCase {
  TriMesh rest;
  std::unique_ptr<ClothModel> cloth;
  GarmentGraph graph;
  Points x_prev, x_curr;
  GridCase(int side, int coarse_levels) {
    rest = testing::grid_mesh(side, side, 0.01);
    const int n = side * side;
    cloth = std::make_unique<ClothModel>(
        ClothModel::build(rest, Material{}, {n - side, n - 1}, fmt::format("grid{}", side)));
    graph = GarmentGraph::build(rest, cloth->pinned, coarse_levels, fmt::format("grid{}", side));
    x_curr = rest.vertices;
    x_prev = x_curr;
    x_prev.col(2).array() += 0.002;  // falling at 2 mm per frame
  }
  GarmentStepInput input() const {
    GarmentStepInput in;
    in.graph = &graph;
    in.x_prev = &x_prev;
    in.x_curr = &x_curr;
    in.mass = &cloth->mass;
    in.material = cloth->material;
    return in;
  }
};

// The default garments, a random network with normalisers frozen on one step of each, one step's
// input per garment (frame 20 of the first training motion), and the grids.
struct Context {
  NetworkConfig config;
  std::unique_ptr<TrainingData> data;
  PhysicsParams physics;
  ModelData model;
  std::vector<std::unique_ptr<Sequence>> sequences;
  std::vector<std::unique_ptr<GridCase>> grids;

  Context() {
    config.latent_size = 128;
    data = std::make_unique<TrainingData>(kGarments, config);
    torch::manual_seed(3);
    const HoodNetwork network(config);
    Normalizers norm = Normalizers::for_config(config);
    GraphBuilder builder(config);
    GraphBatch batch;
    for (size_t g = 0; g < kGarments.size(); ++g) {
      SequenceStart start;
      start.garment = static_cast<int>(g);
      start.motion = data->motion_indices(false).front();
      start.frame = 20;
      start.material = data->garments()[g].material;
      start.settle = false;
      start.training_protocol = false;
      std::mt19937_64 rng(g);
      sequences.push_back(
          std::make_unique<Sequence>(*data, start, physics, 1.0 / 30, 1.0 / 3, rng));
      sequences.back()->prepare_step();
      builder.begin(&batch);
      builder.add(sequences.back()->graph_input(), &batch);
      builder.finish(&batch);
      accumulate_batch(batch, &norm);
      const Points& a = sequences.back()->skinned_acceleration();
      const std::vector<float> af(a.data(), a.data() + a.size());
      norm.output.accumulate(af.data(), a.rows(), 3);
    }
    norm.freeze();
    model = export_model(network, norm);
    for (int side : kGridSides) {
      grids.push_back(std::make_unique<GridCase>(side, config.num_coarse_levels));
    }
  }
  static Context& get() {
    static Context c;
    return c;
  }
  // Case c: the garments first, then the grids.
  static int num_cases() { return static_cast<int>(kGarments.size() + kGridSides.size()); }
  static std::string name(int c) {
    return c < static_cast<int>(kGarments.size())
               ? kGarments[static_cast<size_t>(c)]
               : fmt::format("grid{}",
                             kGridSides[c - kGarments.size()] * kGridSides[c - kGarments.size()]);
  }
  GarmentStepInput input(int c) const {
    return c < static_cast<int>(kGarments.size()) ? sequences[static_cast<size_t>(c)]->graph_input()
                                                  : grids[c - kGarments.size()]->input();
  }
};

double peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmHWM:") {
      double kb = 0;
      in >> kb;
      return kb / 1024.0;
    }
    std::getline(in, key);
  }
  return 0;
}

// Median wall ms of every benchmark, for the scaling fit after the run.
std::map<std::string, double>& medians() {
  static std::map<std::string, double> m;
  return m;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

template <class F>
void timed_loop(benchmark::State& state, const std::string& key, F&& step) {
  std::vector<double> ms;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    step();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  medians()[key] = median_of(ms);
  state.counters["median_ms"] = median_of(ms);
  state.counters["peak_rss_MB"] = peak_rss_mb();
}

// The engine's kernels: "" AVX-512 (the default), "_avx2" held to its AVX2 kernels (what the
// AVX-512 ones add), "_bf16" on its AVX512_BF16 kernels (EngineOptions::bf16; the counter
// bf16_deviation is max |a_bf16 - a_f32| / max |a_f32| on the case's step).
void run_engine(benchmark::State& state, int c, int threads, const std::string& kernels) {
  Context& ctx = Context::get();
  EngineOptions options;
  options.threads = threads;
  options.avx512 = kernels != "_avx2";
  options.bf16 = kernels == "_bf16";
  InferenceEngine engine(ctx.model, options);
  const std::vector<GarmentStepInput> inputs{ctx.input(c)};
  std::vector<Points> out;
  engine.predict(inputs, &out);  // first frame: buffers grow
  if (options.bf16) {
    InferenceEngine f32(ctx.model, EngineOptions{});
    const std::vector<float> reference = f32.forward(engine.last_batch());
    const std::vector<float>& rounded = engine.forward(engine.last_batch());
    float diff = 0, scale = 0;
    for (size_t i = 0; i < reference.size(); ++i) {
      diff = std::max(diff, std::abs(rounded[i] - reference[i]));
      scale = std::max(scale, std::abs(reference[i]));
    }
    state.counters["bf16_deviation"] = scale > 0 ? diff / scale : 0.0f;
  }
  timed_loop(state, fmt::format("engine{}/{}/{}", kernels, Context::name(c), threads), [&] {
    engine.predict(inputs, &out);
    benchmark::DoNotOptimize(out.front().data());
  });
  state.counters["vertices"] = inputs.front().x_curr->rows();
  state.counters["nodes"] = engine.stats().num_nodes;
  state.counters["GFLOP/s"] =
      benchmark::Counter(1e-9 * static_cast<double>(engine.stats().last_forward_flops),
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["workspace_MB"] = static_cast<double>(engine.stats().buffer_bytes) / (1 << 20);
  state.counters["simd"] = engine.stats().simd ? 1 : 0;
  state.counters["avx512"] = engine.stats().avx512 ? 1 : 0;
  state.counters["bf16"] = engine.stats().bf16 ? 1 : 0;
}

void run_libtorch(benchmark::State& state, int c, int threads) {
  Context& ctx = Context::get();
  configure_torch_runtime(threads);
  // libtorch's thread setting does not reach OpenBLAS's own pool (its matrix products): set that
  // pool too, so that "threads" is what both use.
  state.counters["blas_threads_set"] = set_blas_threads(threads) ? 1 : 0;
  NetworkPredictor predictor(ctx.model);
  const std::vector<GarmentStepInput> inputs{ctx.input(c)};
  predictor.predict(inputs);
  timed_loop(state, fmt::format("libtorch/{}/{}", Context::name(c), threads), [&] {
    std::vector<Points> out = predictor.predict(inputs);
    benchmark::DoNotOptimize(out.front().data());
  });
  state.counters["vertices"] = inputs.front().x_curr->rows();
}

// The exact implicit step on the same state (Newton from coasting, the scenes' settings).
void run_newton(benchmark::State& state, int c) {
  Context& ctx = Context::get();
  NewtonSolver solver;
  const bool garment = c < static_cast<int>(kGarments.size());
  std::unique_ptr<IncrementalPotential> own;
  StepInputs own_inputs;
  const IncrementalPotential* potential = nullptr;
  const StepInputs* inputs = nullptr;
  if (garment) {
    potential = &ctx.sequences[static_cast<size_t>(c)]->potential();
    inputs = &ctx.sequences[static_cast<size_t>(c)]->step_inputs();
  } else {
    const GridCase& g = *ctx.grids[c - kGarments.size()];
    own = std::make_unique<IncrementalPotential>(*g.cloth, ctx.physics);
    own_inputs.x_prev = &g.x_prev;
    own_inputs.x_curr = &g.x_curr;
    own->prepare(own_inputs);
    potential = own.get();
    inputs = &own_inputs;
  }
  const Points start = 2.0 * *inputs->x_curr - *inputs->x_prev;
  int iterations = 0;
  timed_loop(state, fmt::format("newton/{}", Context::name(c)), [&] {
    Points x = start;
    iterations = solver.solve(*potential, *inputs, x).iterations;
    benchmark::DoNotOptimize(x.data());
  });
  state.counters["vertices"] = inputs->x_curr->rows();
  state.counters["iterations"] = iterations;
}

// The machine's single-precision GEMM rate through libtorch (OpenBLAS), n x n by n x n.
void run_sgemm(benchmark::State& state, int n, int threads) {
  configure_torch_runtime(threads);
  state.counters["blas_threads_set"] = set_blas_threads(threads) ? 1 : 0;
  const torch::Tensor a = torch::rand({n, n}), b = torch::rand({n, n});
  torch::Tensor c = torch::mm(a, b);
  for (auto _ : state) {
    torch::mm_out(c, a, b);
    benchmark::DoNotOptimize(c.data_ptr<float>());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2e-9 * n * n * static_cast<double>(n),
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

// The rest switch on the cape scene with the engine (network solver, the random model): moving,
// the body swaying; still, the body at rest and the garment at rest on it (settled by Newton
// until the switch put it to sleep, then handed to the network solver).
struct RestContext {
  std::filesystem::path weights;
  SceneModel newton_model, network_model;
  SceneState rested;
  static SceneConfig cape_config() {
    return SceneConfig::load(std::string(HOOD_SOURCE_DIR) + "/config/scenes/cape.yaml");
  }
  RestContext() {
    weights = std::filesystem::temp_directory_path() / "bench_engine_model.safetensors";
    save_model(Context::get().model, weights.string());
    SceneConfig config = cape_config();
    config.solver = "newton";
    newton_model = SceneModel::build(config);
    config.solver = "network";
    config.network.weights = weights.string();
    network_model = SceneModel::build(config);
    Simulator sim(newton_model);
    sim.reset(rested);
    const BodyFrame still = rest_frame(newton_model);
    for (int k = 0; k < 600 && !rested.last_reports.front().asleep; ++k) sim.step(rested, still);
    if (!rested.last_reports.front().asleep) {
      throw Error("bench_engine: the cape did not come to rest on the still body in 600 steps");
    }
  }
  static RestContext& get() {
    static RestContext c;
    return c;
  }
};

void run_rest(benchmark::State& state, bool moving) {
  RestContext& ctx = RestContext::get();
  Simulator sim(ctx.network_model);
  SceneState s = ctx.rested;
  const BodyFrame rest = rest_frame(ctx.network_model);
  std::vector<BodyFrame> frames(60, rest);
  for (size_t k = 0; k < frames.size(); ++k) {
    if (moving) frames[k].body.col(1).array() += 0.03 * std::sin(0.2 * static_cast<double>(k));
  }
  size_t k = 0;
  int asleep = 0, steps = 0;
  timed_loop(state, moving ? "rest/moving" : "rest/still", [&] {
    sim.step(s, frames[k]);
    k = (k + 1) % frames.size();
    asleep += s.last_reports.front().asleep ? 1 : 0;
    ++steps;
  });
  state.counters["asleep_share"] = steps > 0 ? static_cast<double>(asleep) / steps : 0.0;
}

void register_benchmarks() {
  for (int c = 0; c < Context::num_cases(); ++c) {
    const std::string name = Context::name(c);
    const bool big = c >= static_cast<int>(kGarments.size()) + 3;  // 16k and 64k
    for (int t : {1, 2}) {
      for (const std::string kernels : {"", "_avx2", "_bf16"}) {
        benchmark::RegisterBenchmark(
            fmt::format("engine{}/{}/threads:{}", kernels, name, t).c_str(),
            [c, t, kernels](benchmark::State& state) { run_engine(state, c, t, kernels); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
      benchmark::RegisterBenchmark(fmt::format("libtorch/{}/threads:{}", name, t).c_str(),
                                   [c, t](benchmark::State& state) { run_libtorch(state, c, t); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
    auto* newton =
        benchmark::RegisterBenchmark(fmt::format("newton/{}", name).c_str(),
                                     [c](benchmark::State& state) { run_newton(state, c); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    if (big) newton->Iterations(2);
  }
  for (int t : {1, 2}) {
    benchmark::RegisterBenchmark(fmt::format("sgemm/1024/threads:{}", t).c_str(),
                                 [t](benchmark::State& state) { run_sgemm(state, 1024, t); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  for (bool moving : {true, false}) {
    benchmark::RegisterBenchmark(moving ? "rest/cape/moving" : "rest/cape/still",
                                 [moving](benchmark::State& state) { run_rest(state, moving); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

// Least-squares slope of log(ms) against log(vertices) over the grids, per method.
void print_scaling() {
  for (const std::string method : {"engine", "engine_avx2", "libtorch", "newton"}) {
    for (const std::string threads : {"/1", "/2", ""}) {
      std::vector<double> lx, ly;
      for (int side : kGridSides) {
        const auto it = medians().find(
            fmt::format("{}/grid{}{}", method, side * side, method == "newton" ? "" : threads));
        if (it == medians().end() || it->second <= 0) continue;
        lx.push_back(std::log(static_cast<double>(side) * side));
        ly.push_back(std::log(it->second));
      }
      if ((method == "newton") != threads.empty() || lx.size() < 2) continue;
      const double n = static_cast<double>(lx.size());
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (size_t i = 0; i < lx.size(); ++i) {
        sx += lx[i];
        sy += ly[i];
        sxx += lx[i] * lx[i];
        sxy += lx[i] * ly[i];
      }
      fmt::print("scaling exponent {}{}: {:.3f} over {} grids (ms ~ vertices^p)\n", method,
                 threads.empty() ? "" : fmt::format(" threads:{}", threads.substr(1)),
                 (n * sxy - sx * sy) / (n * sxx - sx * sx), lx.size());
    }
  }
  const auto still = medians().find("rest/still"), moving = medians().find("rest/moving");
  if (still != medians().end() && moving != medians().end() && moving->second > 0) {
    fmt::print("rest switch: still scene {:.3f} ms vs moving {:.3f} ms per frame ({:.1f}%)\n",
               still->second, moving->second, 100.0 * still->second / moving->second);
  }
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  // libtorch's OpenMP threads must not busy-wait (torch_runtime.h).
  hood_cloth::reexec_with_passive_openmp(argv);
  hood_cloth::register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  hood_cloth::print_scaling();
  return 0;
}
