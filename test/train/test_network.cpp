// The libtorch network: parameter naming, agreement with a direct evaluation of the method
// doc's equations, gradients reaching every parameter, export/import reproducing outputs.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../common/temp_dir.h"
#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/train/network.h"
#include "hood_cloth/train/physics_loss.h"
#include "train_test_util.h"

namespace hood_cloth {
namespace {

NetworkConfig small_config() {
  NetworkConfig c;
  c.latent_size = 16;
  c.mlp_hidden_layers = 2;
  c.schedule = "f,c0|d:c0,c1|d:c1|u:c0,c1|u:f,c0|f";
  return c;
}

// A normalised batch of two copies of the small scene (the second without a body).
struct Inputs {
  testing::SmallScene scene;
  GraphBatch batch;
  Normalizers norm;
  explicit Inputs(const NetworkConfig& config) : norm(Normalizers::for_config(config)) {
    GraphBuilder builder(config);
    builder.begin(&batch);
    builder.add(scene.input(), &batch);
    GarmentStepInput bare = scene.input();
    bare.body_curr = bare.body_next = bare.body_prev = bare.body_normals = nullptr;
    bare.body_grid = nullptr;
    builder.add(bare, &batch);
    builder.finish(&batch);
    accumulate_batch(batch, &norm);
    const float acc[6] = {0.001f, -0.002f, 0.0005f, -0.001f, 0.0f, 0.003f};
    norm.output.accumulate(acc, 2, 3);
    norm.freeze();
    normalize_batch(norm, &batch);
  }
};

// MLP of the naming contract, evaluated directly from the named parameters.
torch::Tensor mlp(const std::map<std::string, torch::Tensor>& p, const std::string& name,
                  torch::Tensor x) {
  for (int i = 0;; ++i) {
    const auto w = p.find(fmt::format("{}.linear{}.weight", name, i));
    if (w == p.end()) break;
    if (i > 0) x = torch::relu(x);
    x = torch::matmul(x, w->second.t()) + p.at(fmt::format("{}.linear{}.bias", name, i));
  }
  const auto ln = p.find(name + ".norm.weight");
  if (ln != p.end()) {
    x = torch::layer_norm(x, {x.size(1)}, ln->second, p.at(name + ".norm.bias"), 1e-5);
  }
  return x;
}

// Method doc section 3, literally: e <- e + f_e([v_dst, v_src, e]) per edge set, then
// v <- v + f_v([v, sum e_body, sum e_level...]); body edges restricted per step.
torch::Tensor reference_forward(const HoodNetwork& net, const GraphBatch& b) {
  std::map<std::string, torch::Tensor> p;
  for (const auto& item : net->named_parameters()) p[item.key()] = item.value();
  const GraphTensors g = to_tensors(b, net->steps());
  const auto emb = [](const torch::Tensor& w) {
    const torch::Tensor n = w.norm(2, 1, true);
    return torch::where(n > 1, w / n, w);
  };
  const torch::Tensor f = g.node_features;
  torch::Tensor v = mlp(
      p, "encoder.node",
      torch::cat({f.narrow(1, 0, 3), emb(p.at("embedding.node_type.weight")).index({g.node_type}),
                  emb(p.at("embedding.level.weight")).index({g.node_level}), f.narrow(1, 3, 8)},
                 1));
  std::map<int, torch::Tensor> e;
  for (int l : schedule_levels(net->steps())) {
    e[l] = mlp(p, fmt::format("encoder.edge{}", l), g.levels[l].features);
  }
  torch::Tensor eb = mlp(p, "encoder.body_edge", g.body.features);
  const int pairs = b.num_body_pairs();
  for (size_t k = 0; k < net->steps().size(); ++k) {
    const ScheduleStep& s = net->steps()[k];
    std::vector<std::int64_t> rows;
    for (int dir = 0; dir < 2; ++dir) {
      for (int q = 0; q < pairs; ++q) {
        const std::int64_t cloth_node = b.body.senders[q];
        bool in = s.body_levels.empty();
        for (int l : s.body_levels) in = in || b.on_level[l][cloth_node];
        if (in) rows.push_back(q + dir * pairs);
      }
    }
    const torch::Tensor r = torch::tensor(rows, torch::kInt64);
    const auto message = [&](const std::string& name, const torch::Tensor& snd,
                             const torch::Tensor& rcv, const torch::Tensor& lat) {
      return mlp(p, name, torch::cat({v.index({rcv}), v.index({snd}), lat}, 1));
    };
    const torch::Tensor mb = message(fmt::format("block{}.body_edge", k), g.body.senders.index({r}),
                                     g.body.receivers.index({r}), eb.index({r}));
    std::vector<torch::Tensor> inputs{
        v, torch::zeros_like(v).index_add(0, g.body.receivers.index({r}), mb)};
    std::vector<torch::Tensor> ml;
    for (int l : s.levels) {
      ml.push_back(message(fmt::format("block{}.edge{}", k, l), g.levels[l].senders,
                           g.levels[l].receivers, e[l]));
      inputs.push_back(torch::zeros_like(v).index_add(0, g.levels[l].receivers, ml.back()));
    }
    v = v + mlp(p, fmt::format("block{}.node", k), torch::cat(inputs, 1));
    for (size_t i = 0; i < s.levels.size(); ++i) e[s.levels[i]] = e[s.levels[i]] + ml[i];
    eb = eb.index_add(0, r, mb);
  }
  return mlp(p, "decoder", v.narrow(0, 0, b.num_cloth));
}

TEST(HoodNetwork, ParametersFollowTheModelFileContract) {
  for (const NetworkConfig& c : {small_config(), NetworkConfig()}) {
    HoodNetwork net(c);
    std::map<std::string, std::vector<std::int64_t>> got;
    for (const auto& item : net->named_parameters()) got[item.key()] = item.value().sizes().vec();
    EXPECT_EQ(got, parameter_shapes(c));
  }
}

TEST(HoodNetwork, ForwardMatchesTheDirectEvaluationOfTheMethod) {
  torch::manual_seed(3);
  const NetworkConfig c = small_config();
  HoodNetwork net(c);
  Inputs in(c);
  ASSERT_GT(in.batch.num_body_pairs(), 0);
  const GraphTensors g = to_tensors(in.batch, net->steps());
  torch::NoGradGuard no_grad;
  const torch::Tensor out = net->forward(g);
  ASSERT_EQ(out.sizes().vec(), (std::vector<std::int64_t>{in.batch.num_cloth, 3}));
  const torch::Tensor ref = reference_forward(net, in.batch);
  EXPECT_LT((out - ref).abs().max().item<double>(), 2e-5);
  EXPECT_GT(out.abs().max().item<double>(), 1e-2);  // not trivially zero
  // The second garment copy lacks a body: its output differs from the first's.
  const torch::Tensor a = out.narrow(0, 0, 81), b = out.narrow(0, 81, 81);
  EXPECT_GT((a - b).abs().max().item<double>(), 1e-4);
}

TEST(HoodNetwork, IntegrationAndGradientsReachEveryParameter) {
  torch::manual_seed(5);
  const NetworkConfig c = small_config();
  HoodNetwork net(c);
  Inputs in(c);
  const GraphTensors g = to_tensors(in.batch, net->steps());
  const torch::Tensor x = integrate(g, net->forward(g), in.norm.output);
  // Pinned vertex 0 sits at its target exactly.
  const Points xp = tensor_points(x);
  EXPECT_NEAR((xp.row(0) - in.scene.targets.row(0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((xp.row(81) - in.scene.targets.row(0)).norm(), 0.0, 1e-6);

  Material m;
  const ClothModel cloth = ClothModel::build(in.scene.cloth, m, {0});
  PhysicsParams params;
  IncrementalPotential pot(cloth, params);
  StepInputs si;
  si.x_prev = &in.scene.x_prev;
  si.x_curr = &in.scene.x_curr;
  si.pin_targets = &in.scene.targets;
  pot.prepare(si);
  const ClothTensors ct = ClothTensors::build(cloth, params, torch::kFloat32);
  const StepTensors st = StepTensors::build(pot, torch::kFloat32);
  const torch::Tensor loss = physics_loss(ct, st, params, x.narrow(0, 0, 81)).total() +
                             physics_loss(ct, st, params, x.narrow(0, 81, 81)).total();
  loss.backward();
  for (const auto& item : net->named_parameters()) {
    ASSERT_TRUE(item.value().grad().defined()) << item.key();
    torch::Tensor grad = item.value().grad();
    if (item.key() == "embedding.node_type.weight") {
      // No node of type body-omitted exists in our graphs (see network_config.h).
      EXPECT_EQ(grad[kNodeBodyOmitted].abs().max().item<float>(), 0.0f);
      grad = torch::cat({grad.narrow(0, 0, kNodeBodyOmitted),
                         grad.narrow(0, kNodeBodyOmitted + 1, kNumNodeTypes - 3)});
      for (int r = 0; r < grad.size(0); ++r) {
        EXPECT_GT(grad[r].abs().max().item<float>(), 0.0f) << "node type row " << r;
      }
      continue;
    }
    EXPECT_GT(grad.abs().max().item<float>(), 0.0f) << item.key();
    EXPECT_TRUE(torch::isfinite(grad).all().item<bool>()) << item.key();
  }
}

TEST(HoodNetwork, ExportedModelReproducesTheOutputsExactly) {
  testing::TempDir dir;
  const NetworkConfig c = small_config();
  torch::manual_seed(11);
  HoodNetwork net(c);
  Inputs in(c);
  const std::string path = dir.file("model.safetensors");
  save_model(export_model(net, in.norm, {{"note", "test"}}), path);

  torch::manual_seed(12);  // a different initialisation, overwritten by the import
  HoodNetwork other(c);
  const ModelData loaded = load_model(path);
  import_weights(loaded, other);
  EXPECT_EQ(loaded.metadata.at("note"), "test");
  EXPECT_TRUE(loaded.normalizers.frozen());

  torch::NoGradGuard no_grad;
  const GraphTensors g = to_tensors(in.batch, net->steps());
  const torch::Tensor a = integrate(g, net->forward(g), in.norm.output);
  const torch::Tensor b = integrate(g, other->forward(g), loaded.normalizers.output);
  EXPECT_TRUE(torch::equal(a, b));

  NetworkConfig wider = c;
  wider.latent_size = 32;
  HoodNetwork mismatched(wider);
  EXPECT_THROW(import_weights(loaded, mismatched), ModelError);
}

}  // namespace
}  // namespace hood_cloth
