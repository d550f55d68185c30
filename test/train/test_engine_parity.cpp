// The float32 inference engine (model/engine.h) against the libtorch network it reimplements: a
// random HoodNetwork with normalisers frozen as the trainer freezes them, exported to a model
// file, run by NetworkPredictor and by the engine on the bundled garments, one step and over a
// 100-frame rollout in which each is fed its own outputs.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <utility>

#include "../common/temp_dir.h"
#include "hood_cloth/model/engine.h"
#include "hood_cloth/train/network.h"
#include "hood_cloth/train/training_data.h"

namespace hood_cloth {
namespace {

constexpr double kTolerance = 1e-4;  // relative, max-norm

NetworkConfig parity_config() {
  NetworkConfig c;  // HOOD's schedule, 2 coarse levels; a narrower latent keeps libtorch quick
  c.latent_size = 32;
  c.mlp_hidden_layers = 2;
  return c;
}

const std::vector<std::string>& garment_names() {
  static const std::vector<std::string> names{"cape", "skirt", "towel", "tube_top"};
  return names;
}

SequenceStart evaluation_start(const TrainingData& data, int garment) {
  SequenceStart s;
  s.garment = garment;
  s.motion = data.motion_indices(false).front();
  s.frame = 0;
  s.material = data.garments()[garment].material;
  s.settle = false;
  s.training_protocol = false;
  return s;
}

// The bundled garments (data/garments, through TrainingData as the other train tests load them),
// a random network, and its model file with normalisers frozen on a first step of every garment.
struct Fixture {
  NetworkConfig config;
  TrainingData data{garment_names(), config};
  PhysicsParams physics;
  HoodNetwork network{nullptr};
  ModelData model;

  explicit Fixture(NetworkConfig c = parity_config()) : config(std::move(c)) {
    torch::manual_seed(11);
    network = HoodNetwork(config);
    Normalizers norm = Normalizers::for_config(config);
    GraphBuilder builder(config);
    GraphBatch batch;
    for (size_t g = 0; g < data.garments().size(); ++g) {
      std::mt19937_64 rng(g);
      Sequence seq(data, evaluation_start(data, static_cast<int>(g)), physics, 1.0 / 30, 1.0 / 3,
                   rng);
      for (int k = 0; k < 3; ++k) {
        seq.prepare_step();
        builder.begin(&batch);
        builder.add(seq.graph_input(), &batch);
        builder.finish(&batch);
        accumulate_batch(batch, &norm);
        // The trainer collects the output statistics from the skinned motion's accelerations.
        const Points& a = seq.skinned_acceleration();
        std::vector<float> af(a.data(), a.data() + a.size());
        norm.output.accumulate(af.data(), a.rows(), 3);
        seq.finish_step(seq.x_curr() + (seq.x_curr() - seq.x_prev()));
      }
    }
    norm.freeze();
    testing::TempDir dir;
    save_model(export_model(network, norm), dir.file("model.safetensors"));
    model = load_model(dir.file("model.safetensors"));
  }
  static Fixture& get() {
    static Fixture f;
    return f;
  }

  // libtorch's accelerations (m per frame^2) on a normalised batch.
  std::vector<float> torch_accelerations(const GraphBatch& batch) {
    torch::NoGradGuard no_grad;
    const GraphTensors g = to_tensors(batch, network->steps());
    const torch::Tensor out = network->forward(g);
    std::vector<float> mean, stddev;
    for (double m : model.normalizers.output.mean()) mean.push_back(static_cast<float>(m));
    for (double s : model.normalizers.output.stddev()) stddev.push_back(static_cast<float>(s));
    const torch::Tensor a = (out * torch::tensor(stddev) + torch::tensor(mean)).contiguous();
    return std::vector<float>(a.data_ptr<float>(), a.data_ptr<float>() + a.numel());
  }
};

// max |a - b| / max |b|
double relative_error(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double diff = 0, scale = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(a[i] - b[i])));
    scale = std::max(scale, static_cast<double>(std::abs(b[i])));
  }
  return diff / std::max(scale, 1e-30);
}

double relative_error(const Points& a, const Points& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-30);
}

// Every garment of the fixture at frame 20 of the first training motion, prepared for a step
// (sequence g's noise seeded by seed + g); `inputs` point into the sequences.
struct Frame20 {
  std::vector<std::unique_ptr<Sequence>> seqs;
  std::vector<GarmentStepInput> inputs;
  Frame20(Fixture& f, unsigned seed) {
    for (size_t g = 0; g < f.data.garments().size(); ++g) {
      std::mt19937_64 rng(seed + g);
      SequenceStart start = evaluation_start(f.data, static_cast<int>(g));
      start.frame = 20;
      seqs.push_back(std::make_unique<Sequence>(f.data, start, f.physics, 1.0 / 30, 1.0 / 3, rng));
      seqs.back()->prepare_step();
      inputs.push_back(seqs.back()->graph_input());
    }
  }
};

TEST(EngineParity, OneStepOnEveryBundledGarmentMatchesLibtorch) {
  Fixture& f = Fixture::get();
  NetworkPredictor predictor(f.model);
  EngineOptions options;
  options.threads = 2;
  InferenceEngine engine(f.model, options);
  const Frame20 at(f, 100);
  const std::vector<GarmentStepInput>& inputs = at.inputs;
  double worst_a = 0, worst_x = 0;
  // Each garment alone, then all four as one batch.
  std::vector<std::vector<GarmentStepInput>> batches;
  for (const GarmentStepInput& in : inputs) batches.push_back({in});
  batches.push_back(inputs);
  for (const auto& batch : batches) {
    const std::vector<Points> expected = predictor.predict(batch);
    std::vector<Points> actual;
    engine.predict(batch, &actual);
    ASSERT_EQ(actual.size(), expected.size());
    for (size_t i = 0; i < actual.size(); ++i) {
      const double e = relative_error(actual[i], expected[i]);
      EXPECT_LT(e, kTolerance) << batch[i].graph->name;
      worst_x = std::max(worst_x, e);
    }
    const GraphBatch& normalised = engine.last_batch();
    if (batch.size() > 1) {
      EXPECT_GT(normalised.body.size(), 0);  // (the towel alone has no body edges)
    }
    const double e = relative_error(engine.forward(normalised), f.torch_accelerations(normalised));
    EXPECT_LT(e, kTolerance);
    worst_a = std::max(worst_a, e);
  }
  std::printf(
      "[ parity   ] one step, 4 garments: max relative error accelerations %.3g, "
      "positions %.3g\n",
      worst_a, worst_x);
}

TEST(EngineParity, RolloutOf100FramesMatchesLibtorchAtEveryFrame) {
  Fixture& f = Fixture::get();
  NetworkPredictor predictor(f.model);
  EngineOptions options;
  options.threads = 2;
  InferenceEngine engine(f.model, options);
  const int garment = 1;  // skirt: the largest, pinned at the waist, on the body
  ASSERT_EQ(f.data.garments()[garment].name, "skirt");
  const SequenceStart start = evaluation_start(f.data, garment);
  const int frames = 100;
  ASSERT_GE(f.data.sequence_length(f.data.garments()[garment], start.motion), frames + 1);
  std::mt19937_64 rng_torch(5), rng_engine(5);
  Sequence torch_seq(f.data, start, f.physics, 1.0 / 30, 1.0 / 3, rng_torch);
  Sequence engine_seq(f.data, start, f.physics, 1.0 / 30, 1.0 / 3, rng_engine);
  ASSERT_EQ(torch_seq.x_curr(), engine_seq.x_curr());
  double worst_a = 0, worst_x = 0, worst_dx = 0;
  std::vector<Points> actual;
  for (int k = 0; k < frames; ++k) {
    torch_seq.prepare_step();
    engine_seq.prepare_step();
    const Points expected = predictor.predict({torch_seq.graph_input()}).front();
    engine.predict({engine_seq.graph_input()}, &actual);
    const double e = relative_error(actual[0], expected);
    ASSERT_LT(e, kTolerance) << "frame " << k;
    worst_x = std::max(worst_x, e);
    worst_dx = std::max(worst_dx, (actual[0] - expected).cwiseAbs().maxCoeff());
    // Accelerations on the engine's own inputs of this frame.
    const GraphBatch& normalised = engine.last_batch();
    const double ea = relative_error(engine.forward(normalised), f.torch_accelerations(normalised));
    ASSERT_LT(ea, kTolerance) << "frame " << k;
    worst_a = std::max(worst_a, ea);
    torch_seq.finish_step(expected);
    engine_seq.finish_step(actual[0]);
  }
  std::printf(
      "[ parity   ] skirt (%d vertices), %d-frame rollout: max relative error "
      "accelerations %.3g, positions %.3g (%.3g m)\n",
      static_cast<int>(engine_seq.x_curr().rows()), frames, worst_a, worst_x, worst_dx);
}

// Every garment at frame 20 (noise seeded by `seed`) through the engine and through libtorch, on
// f's model: positions from predict() and accelerations from forward() agree within kTolerance.
// Returns the engine's last normalised batch.
const GraphBatch& expect_engine_matches_libtorch(Fixture& f, InferenceEngine& engine,
                                                 unsigned seed) {
  NetworkPredictor predictor(f.model);
  const Frame20 at(f, seed);
  const std::vector<GarmentStepInput>& inputs = at.inputs;
  const std::vector<Points> expected = predictor.predict(inputs);
  std::vector<Points> actual;
  engine.predict(inputs, &actual);
  EXPECT_EQ(actual.size(), expected.size());
  for (size_t i = 0; i < actual.size() && i < expected.size(); ++i) {
    EXPECT_LT(relative_error(actual[i], expected[i]), kTolerance) << inputs[i].graph->name;
  }
  const GraphBatch& normalised = engine.last_batch();
  EXPECT_LT(relative_error(engine.forward(normalised), f.torch_accelerations(normalised)),
            kTolerance);
  return normalised;
}

// The single-level baseline (config/train/single_level.yaml: no coarse levels, every step on
// the mesh edges) runs on the same engine code paths with nothing to pool or broadcast.
TEST(EngineParity, SingleLevelNetworkMatchesLibtorch) {
  NetworkConfig config = parity_config();
  config.num_coarse_levels = 0;
  config.schedule = "f|f|f";
  Fixture f(config);
  InferenceEngine engine(f.model);
  expect_engine_matches_libtorch(f, engine, 200);
}

// The Jacobi-step node feature (3 more node columns, config/train/small_relaxed_jacobi.yaml)
// reaches both forwards the same way, through a model file that stores the flag.
TEST(EngineParity, JacobiStepFeatureNetworkMatchesLibtorch) {
  NetworkConfig config = parity_config();
  config.jacobi_step_feature = true;
  Fixture f(config);
  ASSERT_TRUE(f.model.config.jacobi_step_feature);
  ASSERT_EQ(f.model.normalizers.node.size(), kNodeNormalizedFeatures + kJacobiStepFeatures);
  InferenceEngine engine(f.model);
  const GraphBatch& normalised = expect_engine_matches_libtorch(f, engine, 300);
  EXPECT_EQ(normalised.node_width, kNodeContinuousFeatures + kJacobiStepFeatures);
  // A plain model's engine refuses the wider batch rather than read it wrongly.
  InferenceEngine plain(Fixture::get().model);
  EXPECT_THROW(plain.forward(normalised), ModelError);
}

}  // namespace
}  // namespace hood_cloth
