// The float32 inference engine without libtorch: output shapes, model and batch checks, no
// allocation once a size has been seen, thread-count independence, and the body-edge switch.
// Parity with the libtorch network is tested in test/train/test_engine_parity.cpp.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>

#include "../common/count_allocations.h"
#include "../common/random_model.h"
#include "../train/train_test_util.h"
#include "hood_cloth/model/engine.h"

namespace hood_cloth {
namespace {

// The small network of random_model.h (latent 16, 2 coarse levels, a 6-step U).
NetworkConfig small_config() { return testing::small_network_config(); }

// Two copies of the small scene: one over the body, one without it.
struct Scenes {
  testing::SmallScene scene;
  GarmentStepInput with_body, bare;
  Scenes() : with_body(scene.input()), bare(scene.input()) {
    bare.body_curr = bare.body_next = bare.body_prev = bare.body_normals = nullptr;
    bare.body_grid = nullptr;
  }
};

// A random model of `config` with normalisers frozen on the scenes' batch (as the trainer does
// after its warm-up); null `scenes`: frozen with no statistics.
ModelData random_model(const NetworkConfig& config, const Scenes* scenes, unsigned seed = 1) {
  ModelData m;
  m.config = config;
  std::mt19937 rng(seed);
  for (const auto& [name, shape] : parameter_shapes(config)) {
    std::int64_t numel = 1;
    for (std::int64_t s : shape) numel *= s;
    const bool norm_weight = name.find(".norm.weight") != std::string::npos;
    const double fan_in = shape.size() == 2 ? static_cast<double>(shape[1]) : 1.0;
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<float> values(static_cast<size_t>(numel));
    for (float& v : values) {
      v = norm_weight ? 1.0f + 0.2f * u(rng) : static_cast<float>(u(rng) / std::sqrt(fan_in));
    }
    m.parameters[name] = Tensor::from_f32(shape, values);
  }
  m.normalizers = Normalizers::for_config(config);
  if (scenes == nullptr) {
    m.normalizers.freeze();
    return m;
  }
  GraphBuilder builder(config);
  GraphBatch batch;
  builder.begin(&batch);
  builder.add(scenes->with_body, &batch);
  builder.add(scenes->bare, &batch);
  builder.finish(&batch);
  accumulate_batch(batch, &m.normalizers);
  const float acc[6] = {0.001f, -0.002f, 0.0005f, -0.001f, 0.0f, 0.003f};
  m.normalizers.output.accumulate(acc, 2, 3);
  m.normalizers.freeze();
  return m;
}

double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    d = std::max(d, static_cast<double>(std::abs(a[i] - b[i])));
  }
  return d;
}

double max_abs(const std::vector<float>& a) {
  double d = 0;
  for (float x : a) d = std::max(d, static_cast<double>(std::abs(x)));
  return d;
}

TEST(InferenceEngine, PredictsOneArrayPerGarmentWithPinsAtTheirTargets) {
  const Scenes s;
  const ModelData model = random_model(small_config(), &s);
  InferenceEngine engine(model);
  std::vector<Points> out;
  engine.predict({s.with_body, s.bare}, &out);
  ASSERT_EQ(out.size(), 2u);
  const int n = s.scene.graph.num_vertices();
  for (const Points& x : out) {
    ASSERT_EQ(x.rows(), n);
    EXPECT_TRUE(x.allFinite());
    EXPECT_EQ(x.row(0), s.scene.targets.row(0).cast<float>().cast<double>());  // pinned
    // A random network moves the garment, but by accelerations of the output scale.
    EXPECT_LT((x - s.scene.x_curr).cwiseAbs().maxCoeff(), 0.1);
  }
  EXPECT_EQ(engine.stats().num_cloth, 2 * n);
  EXPECT_GT(engine.stats().num_nodes, 2 * n);  // body nodes of the first copy
  EXPECT_GT(engine.stats().edges_updated, 0);
  EXPECT_FALSE(engine.stats().body_skipped);
  EXPECT_EQ(engine.stats().steps, 1);

  const std::vector<float>& a = engine.forward(engine.last_batch());
  EXPECT_EQ(a.size(), static_cast<size_t>(2 * n) * 3);
  std::vector<float> x;
  InferenceEngine::integrate(engine.last_batch(), a, &x);
  for (int i = 1; i < n; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(static_cast<float>(out[0](i, k)), x[i * 3 + k]);
  }
  // A garment alone gives the same result as in the batch (garments do not interact).
  std::vector<Points> alone;
  engine.predict({s.bare}, &alone);
  EXPECT_LT((alone[0] - out[1]).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(InferenceEngine, RejectsModelsThatDoNotFitTheirConfig) {
  const Scenes s;
  const ModelData good = random_model(small_config(), &s);
  const auto expect_error = [](const ModelData& m, const std::string& what) {
    try {
      InferenceEngine engine(m);
      ADD_FAILURE() << "no error, expected one naming " << what;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  ModelData missing = good;
  missing.parameters.erase("block1.node.linear0.weight");
  expect_error(missing, "block1.node.linear0.weight");
  ModelData misshapen = good;
  misshapen.parameters["encoder.node.linear0.weight"] =
      Tensor::from_f32({16, 3}, std::vector<float>(48, 0.f));
  expect_error(misshapen, "encoder.node.linear0.weight");
  ModelData wrong_type = good;
  wrong_type.parameters["decoder.linear2.bias"] = Tensor::from_f64({3}, {0.0, 0.0, 0.0});
  expect_error(wrong_type, "F64");
  ModelData extra = good;
  extra.parameters["block9.node.linear0.bias"] = Tensor::from_f32({1}, {0.f});
  expect_error(extra, "block9");
  ModelData unfrozen = good;
  unfrozen.normalizers = Normalizers::for_config(good.config);
  expect_error(unfrozen, "not frozen");
  ModelData other_config = good;
  other_config.config.latent_size = 32;  // weights of a latent-16 network
  expect_error(other_config, "shape");

  EngineOptions bad;
  bad.threads = -1;
  EXPECT_THROW(InferenceEngine(good, bad), ModelError);
  bad.threads = 1;
  bad.block_rows = 8;
  EXPECT_THROW(InferenceEngine(good, bad), ModelError);
}

TEST(InferenceEngine, RejectsBatchesThatDoNotFitTheModel) {
  const Scenes s;
  InferenceEngine engine(random_model(small_config(), &s));
  std::vector<Points> out;
  engine.predict({s.with_body}, &out);
  const GraphBatch good = engine.last_batch();
  EXPECT_NO_THROW(engine.forward(good));

  GraphBatch b = good;
  b.levels.resize(2);  // the schedule uses level 2
  EXPECT_THROW(engine.forward(b), ModelError);
  b = good;
  b.node_features.pop_back();
  EXPECT_THROW(engine.forward(b), ModelError);
  b = good;
  b.levels[0].receivers[3] = b.num_nodes;
  EXPECT_THROW(engine.forward(b), ModelError);
  b = good;
  b.levels[1].features.resize(b.levels[1].features.size() - 1);
  EXPECT_THROW(engine.forward(b), ModelError);
  b = good;
  b.node_type[0] = 7;
  EXPECT_THROW(engine.forward(b), ModelError);
  b = good;
  b.body.senders.pop_back();
  b.body.receivers.pop_back();
  b.body.features.resize(b.body.features.size() - kBodyEdgeFeatures);
  EXPECT_THROW(engine.forward(b), ModelError);  // odd number of body edges
  b = good;
  b.on_level[2].clear();  // the body restriction of the coarse steps needs it
  EXPECT_THROW(engine.forward(b), ModelError);

  // A model with fewer coarse levels than the garment graph's is fine; more is not.
  NetworkConfig deeper = small_config();
  deeper.num_coarse_levels = 3;
  deeper.schedule = "f,c2";
  InferenceEngine deep(random_model(deeper, nullptr));
  EXPECT_THROW(deep.predict({s.with_body}, &out), ModelError);  // GraphBuilder: 3 levels only
  std::vector<float> x;
  EXPECT_THROW(InferenceEngine::integrate(good, std::vector<float>(5), &x), ModelError);
}

TEST(InferenceEngine, AllocatesNothingOnceASizeHasBeenSeen) {
  const Scenes s;
  EngineOptions options;
  options.threads = 2;
  InferenceEngine engine(random_model(small_config(), &s), options);
  std::vector<Points> out;
  const std::int64_t at_start = testing::allocations.load();
  engine.predict({s.with_body, s.bare}, &out);
  EXPECT_GT(testing::allocations.load(), at_start);  // the first step allocates (and is counted)
  const std::int64_t growths = engine.stats().buffer_growths;
  const std::size_t bytes = engine.stats().buffer_bytes;
  EXPECT_GT(growths, 0);
  EXPECT_GT(bytes, 0u);
  const double* x0 = out[0].data();
  const double* x1 = out[1].data();
  const float* a = engine.forward(engine.last_batch()).data();
  const std::vector<GarmentStepInput> inputs{s.with_body, s.bare};
  const GraphBatch batch = engine.last_batch();
  for (int step = 0; step < 3; ++step) {
    const std::int64_t before = testing::allocations.load();
    engine.forward(batch);
    EXPECT_EQ(testing::allocations.load(), before) << "forward() allocated";
    engine.predict(inputs, &out);
    EXPECT_EQ(testing::allocations.load(), before) << "predict() allocated";
    EXPECT_EQ(engine.stats().buffer_growths, growths);
    EXPECT_EQ(engine.stats().buffer_bytes, bytes);
    EXPECT_EQ(out[0].data(), x0);
    EXPECT_EQ(out[1].data(), x1);
    EXPECT_EQ(engine.forward(engine.last_batch()).data(), a);
  }
  // A smaller batch fits in the same buffers too.
  engine.predict({s.bare}, &out);
  EXPECT_EQ(engine.stats().buffer_growths, growths);
}

TEST(InferenceEngine, ResultDoesNotDependOnThreadsOrBlockSize) {
  const Scenes s;
  const ModelData model = random_model(small_config(), &s, 7);
  EngineOptions options;
  InferenceEngine one(model, options);
  std::vector<Points> out;
  one.predict({s.with_body, s.bare}, &out);
  const GraphBatch batch = one.last_batch();
  const std::vector<float> reference = one.forward(batch);
  for (int threads : {2, 3}) {
    options.threads = threads;
    InferenceEngine many(model, options);
    EXPECT_EQ(many.stats().threads, threads);
    EXPECT_EQ(many.forward(batch), reference) << threads << " threads";  // bit-identical
  }
  options.threads = 2;
  options.block_rows = 16;  // many blocks and chunks, partial tiles
  InferenceEngine small_blocks(model, options);
  EXPECT_LT(max_abs_diff(small_blocks.forward(batch), reference), 1e-6 * max_abs(reference));
  options.simd = false;  // the portable kernels
  InferenceEngine portable(model, options);
  EXPECT_FALSE(portable.stats().simd);
  EXPECT_LT(max_abs_diff(portable.forward(batch), reference), 1e-5 * max_abs(reference));
}

// Latent 48: three 16-column panels, one pair and one single for the AVX-512 kernels.
ModelData three_panel_model(const Scenes& s) {
  NetworkConfig config = small_config();
  config.latent_size = 48;
  return random_model(config, &s, 11);
}

// Blocks of 16 rows: partial tiles of the 8-row AVX-512 kernels.
EngineOptions partial_tile_options() {
  EngineOptions options;
  options.block_rows = 16;
  return options;
}

// The AVX-512 matrix kernels (where the CPU has AVX512F) against the AVX2 ones: the same fused
// multiply-adds in the same order, so the same bits. Latent 48 is three 16-column panels: one
// pair and one single; blocks of 16 rows leave partial tiles.
TEST(InferenceEngine, Avx512KernelsGiveTheAvx2Bits) {
  const Scenes s;
  const ModelData model = three_panel_model(s);
  EngineOptions options = partial_tile_options();
  options.avx512 = false;
  InferenceEngine avx2(model, options);
  EXPECT_FALSE(avx2.stats().avx512);
  options.avx512 = true;
  InferenceEngine widest(model, options);
#if defined(__x86_64__)
  EXPECT_EQ(widest.stats().avx512, __builtin_cpu_supports("avx512f") != 0);
#endif
  std::vector<Points> out;
  widest.predict({s.with_body, s.bare}, &out);
  const GraphBatch batch = widest.last_batch();
  const std::vector<float> reference = avx2.forward(batch);
  EXPECT_EQ(widest.forward(batch), reference);
  EXPECT_GT(max_abs(reference), 0.0f);
}

// The BF16 kernels (where the CPU has AVX512_BF16) round every layer's input and weights to
// bfloat16 (8 significant bits) and sum in float32: not the float32 bits, but within a bound of
// them. Latent 48 (a panel pair and a single), odd input widths (the 11 + 9 + 4 node-encoder
// features) and blocks of 16 rows (partial tiles) take every path of the kernel.
TEST(InferenceEngine, Bf16KernelsStayWithinTheirBound) {
  const Scenes s;
  const ModelData model = three_panel_model(s);
  EngineOptions options = partial_tile_options();
  InferenceEngine f32(model, options);
  options.bf16 = true;
  InferenceEngine bf16(model, options);
  EXPECT_FALSE(f32.stats().bf16);
  EXPECT_EQ(bf16.stats().bf16, InferenceEngine::bf16_available());
  // What the logs say ran: the BF16 kernels, or float32 ones where the CPU has no BF16.
  EXPECT_EQ(describe_kernels(bf16.stats()),
            bf16.stats().bf16 ? "bfloat16 AVX512_BF16" : describe_kernels(f32.stats()));
  EXPECT_EQ(describe_kernels(f32.stats()).rfind("float32 ", 0), 0u);
  std::vector<Points> out;
  bf16.predict({s.with_body, s.bare}, &out);
  const GraphBatch batch = bf16.last_batch();
  const std::vector<float> reference = f32.forward(batch);
  const std::vector<float> rounded = bf16.forward(batch);
  ASSERT_EQ(rounded.size(), reference.size());
  const double scale = max_abs(reference);
  ASSERT_GT(scale, 0.0);
  const double deviation = max_abs_diff(rounded, reference) / scale;
  std::printf("bf16 against float32: max |difference| / max |value| = %.3g\n", deviation);
  EXPECT_LT(deviation, 1e-2);
  if (bf16.stats().bf16) {
    EXPECT_GT(deviation, 0.0);  // the rounding happened
  } else {
    EXPECT_EQ(rounded, reference);  // no BF16 on this CPU: the float32 kernels
  }
  // The same bits for every thread count (blocks never share a receiver).
  options.threads = 2;
  InferenceEngine two(model, options);
  EXPECT_EQ(two.forward(batch), rounded);
}

TEST(InferenceEngine, SkippingTheBodyIsIdenticalToRunningItOnZeroEdges) {
  const Scenes s;
  const ModelData model = random_model(small_config(), &s, 3);
  for (bool simd : {true, false}) {
    EngineOptions skip, full;
    skip.simd = full.simd = simd;
    full.skip_unused = false;
    InferenceEngine skipping(model, skip), running(model, full);
    std::vector<Points> a, b;
    skipping.predict({s.bare, s.bare}, &a);
    running.predict({s.bare, s.bare}, &b);
    EXPECT_TRUE(skipping.stats().body_skipped);
    EXPECT_FALSE(running.stats().body_skipped);
    ASSERT_EQ(skipping.last_batch().body.size(), 0);
    EXPECT_EQ(skipping.forward(skipping.last_batch()), running.forward(running.last_batch()));
    EXPECT_EQ(a[0], b[0]);
    EXPECT_EQ(a[1], b[1]);
    // With a body the switch changes nothing either.
    skipping.predict({s.with_body}, &a);
    running.predict({s.with_body}, &b);
    EXPECT_FALSE(skipping.stats().body_skipped);
    EXPECT_EQ(a[0], b[0]);
  }
}

}  // namespace
}  // namespace hood_cloth
