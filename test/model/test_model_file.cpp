// The model file: parameter naming contract, save/load round trip, rejection of mismatches.
#include <gtest/gtest.h>

#include "../common/temp_dir.h"
#include "hood_cloth/model/model_file.h"

namespace hood_cloth {
namespace {

ModelData small_model() {
  ModelData m;
  m.config.latent_size = 8;
  m.config.mlp_hidden_layers = 1;
  m.config.schedule = "f,c0|d:c1|u:f";
  m.normalizers = Normalizers::for_config(m.config);
  float value = 0.0f;
  for (const auto& [name, shape] : parameter_shapes(m.config)) {
    std::int64_t numel = 1;
    for (std::int64_t d : shape) numel *= d;
    std::vector<float> v(static_cast<size_t>(numel));
    for (float& x : v) x = (value += 0.25f);
    m.parameters[name] = Tensor::from_f32(shape, v);
  }
  const float rows[6] = {1, 2, 3, 5, 7, 11};
  m.normalizers.output.accumulate(rows, 2, 3);
  m.normalizers.freeze();
  m.metadata["iteration"] = "42";
  return m;
}

TEST(ModelFile, ParameterShapesFollowTheNamingContract) {
  NetworkConfig c;  // HOOD's defaults: latent 128, 2 hidden layers, 15 steps
  const auto s = parameter_shapes(c);
  EXPECT_EQ(s.at("embedding.node_type.weight"), (std::vector<std::int64_t>{4, 9}));
  EXPECT_EQ(s.at("embedding.level.weight"), (std::vector<std::int64_t>{3, 4}));
  EXPECT_EQ(s.at("encoder.node.linear0.weight"), (std::vector<std::int64_t>{128, 24}));
  EXPECT_EQ(s.at("encoder.node.linear2.weight"), (std::vector<std::int64_t>{128, 128}));
  EXPECT_EQ(s.at("encoder.edge2.linear0.weight"), (std::vector<std::int64_t>{128, 12}));
  EXPECT_EQ(s.at("encoder.body_edge.linear0.weight"), (std::vector<std::int64_t>{128, 9}));
  EXPECT_EQ(s.at("block0.edge0.linear0.weight"), (std::vector<std::int64_t>{128, 384}));
  EXPECT_EQ(s.at("block0.node.linear0.weight"), (std::vector<std::int64_t>{128, 512}));
  EXPECT_EQ(s.at("block7.node.linear0.weight"), (std::vector<std::int64_t>{128, 384}));  // c1
  EXPECT_EQ(s.count("block7.edge0.linear0.weight"), 0u);
  EXPECT_EQ(s.at("block14.body_edge.norm.bias"), (std::vector<std::int64_t>{128}));
  EXPECT_EQ(s.at("decoder.linear2.weight"), (std::vector<std::int64_t>{3, 128}));
  EXPECT_EQ(s.count("decoder.norm.weight"), 0u);
  EXPECT_EQ(s.count("block15.node.linear0.weight"), 0u);
}

TEST(ModelFile, SaveLoadRoundTripIsExact) {
  testing::TempDir dir;
  const ModelData m = small_model();
  const std::string path = dir.file("model.safetensors");
  save_model(m, path);
  const ModelData r = load_model(path);
  EXPECT_EQ(r.config.to_json(), m.config.to_json());
  EXPECT_EQ(r.metadata, m.metadata);
  ASSERT_EQ(r.parameters.size(), m.parameters.size());
  for (const auto& [name, t] : m.parameters) EXPECT_EQ(r.parameters.at(name).bytes, t.bytes);
  EXPECT_TRUE(r.normalizers.frozen());
  EXPECT_EQ(r.normalizers.output.mean(), m.normalizers.output.mean());
  EXPECT_EQ(r.normalizers.output.stddev(), m.normalizers.output.stddev());
  EXPECT_EQ(r.normalizers.edge.size(), 3u);
  // The schedule is readable in the metadata for any safetensors tool.
  const TensorFile raw = read_safetensors(path);
  EXPECT_EQ(raw.metadata.at("hood.schedule"), "f,c0|d:c1|u:f");
  EXPECT_EQ(raw.tensors.at("normalizer.output.mean").to_f32("m")[0], 3.0f);
}

TEST(ModelFile, RejectsMismatchedContent) {
  const ModelData m = small_model();
  TensorFile f = model_to_tensors(m);
  const auto expect = [](const TensorFile& file, const std::string& fragment) {
    try {
      model_from_tensors(file, "m.safetensors");
      FAIL() << fragment;
    } catch (const ModelError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("m.safetensors"), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  };
  TensorFile g = f;
  g.tensors.erase("decoder.linear1.bias");
  expect(g, "'decoder.linear1.bias' is missing");
  g = f;
  g.tensors["decoder.linear1.bias"] = Tensor::from_f32({2}, {0, 0});
  expect(g, "expected F32 [3]");
  g = f;
  g.tensors["decoder.linear1.bias"] = Tensor::from_f64({3}, {0, 0, 0});
  expect(g, "is F64");
  g = f;
  g.tensors["stray"] = Tensor::from_f32({1}, {0});
  expect(g, "unexpected tensor 'stray'");
  g = f;
  g.metadata["hood.format"] = "other";
  expect(g, "format 'other'");
  g = f;
  g.metadata.erase("hood.network_config");
  expect(g, "missing");
  g = f;
  g.metadata["hood.schedule"] = "f";
  expect(g, "schedule metadata");
  g = f;
  g.tensors.erase("normalizer.edge1.sum");
  expect(g, "normalizer.edge1.sum");

  ModelData bad = m;
  bad.metadata["hood.x"] = "1";
  EXPECT_THROW(model_to_tensors(bad), ModelError);
  bad = m;
  bad.parameters.erase("encoder.node.norm.weight");
  EXPECT_THROW(model_to_tensors(bad), ModelError);
}

}  // namespace
}  // namespace hood_cloth
