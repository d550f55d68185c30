// bench_engine: ms per frame of the float32 inference engine (model/engine.h) against libtorch's
// NetworkPredictor on the same random HOOD-sized network (latent 128, 2 hidden layers, HOOD's
// 15-step schedule), one garment of the default scene per frame, at 1 and 2 threads. Both times
// include graph building and normalisation. Pick a garment with --benchmark_filter, e.g.
//   bench_engine --benchmark_filter=skirt --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hood_cloth/model/engine.h"
#include "hood_cloth/train/network.h"
#include "hood_cloth/train/torch_runtime.h"
#include "hood_cloth/train/training_data.h"

namespace hood_cloth {
namespace {

const std::vector<std::string> kGarments{"cape", "skirt", "towel", "tube_top"};

// The default garments, a random network with normalisers frozen on one step of each, and one
// step's input per garment (frame 20 of the first training motion).
struct Context {
  NetworkConfig config;
  std::unique_ptr<TrainingData> data;
  PhysicsParams physics;
  ModelData model;
  std::vector<std::unique_ptr<Sequence>> sequences;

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
  }
  static Context& get() {
    static Context c;
    return c;
  }
};

void set_counters(benchmark::State& state, const Context& c, int garment) {
  state.counters["vertices"] = c.data->garments()[garment].rest.num_vertices();
}

void run_engine(benchmark::State& state, int garment, int threads) {
  Context& c = Context::get();
  EngineOptions options;
  options.threads = threads;
  InferenceEngine engine(c.model, options);
  const std::vector<GarmentStepInput> inputs{c.sequences[garment]->graph_input()};
  std::vector<Points> out;
  engine.predict(inputs, &out);  // first frame: buffers grow
  for (auto _ : state) {
    engine.predict(inputs, &out);
    benchmark::DoNotOptimize(out.front().data());
  }
  set_counters(state, c, garment);
  state.counters["nodes"] = engine.stats().num_nodes;
  state.counters["edge_mlps"] = static_cast<double>(engine.stats().edges_updated);
  state.counters["simd"] = engine.stats().simd ? 1 : 0;
}

void run_libtorch(benchmark::State& state, int garment, int threads) {
  Context& c = Context::get();
  configure_torch_runtime(threads);
  NetworkPredictor predictor(c.model);
  const std::vector<GarmentStepInput> inputs{c.sequences[garment]->graph_input()};
  predictor.predict(inputs);
  for (auto _ : state) {
    std::vector<Points> out = predictor.predict(inputs);
    benchmark::DoNotOptimize(out.front().data());
  }
  set_counters(state, c, garment);
}

void register_benchmarks() {
  for (int g = 0; g < static_cast<int>(kGarments.size()); ++g) {
    for (int t : {1, 2}) {
      benchmark::RegisterBenchmark(fmt::format("engine/{}/threads:{}", kGarments[g], t).c_str(),
                                   [g, t](benchmark::State& state) { run_engine(state, g, t); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      benchmark::RegisterBenchmark(fmt::format("libtorch/{}/threads:{}", kGarments[g], t).c_str(),
                                   [g, t](benchmark::State& state) { run_libtorch(state, g, t); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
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
  return 0;
}
