#include "hood_cloth/train/network.h"

#include <fmt/format.h>

#include <cstring>

#include "hood_cloth/train/physics_loss.h"

namespace hood_cloth {
namespace {

torch::Tensor float_tensor(const std::vector<float>& v, std::int64_t rows, std::int64_t cols) {
  if (rows == 0) return torch::zeros({0, cols}, torch::kFloat32);
  return torch::from_blob(const_cast<float*>(v.data()), {rows, cols}, torch::kFloat32).clone();
}

torch::Tensor long_tensor(const std::vector<std::int64_t>& v) {
  if (v.empty()) return torch::zeros({0}, torch::kInt64);
  return torch::from_blob(const_cast<std::int64_t*>(v.data()),
                          {static_cast<std::int64_t>(v.size())}, torch::kInt64)
      .clone();
}

EdgeTensors edge_tensors(const EdgeArrays& e, int width) {
  return {long_tensor(e.senders), long_tensor(e.receivers),
          float_tensor(e.features, e.size(), width)};
}

// Embedding rows scaled to norm <= 1, as torch's max_norm = 1 renormalises them (HOOD).
torch::Tensor renormalised(const torch::Tensor& w) {
  const torch::Tensor norm = w.norm(2, 1, true);
  return w * torch::clamp_max(1.0 / (norm + 1e-7), 1.0);
}

}  // namespace

GraphTensors to_tensors(const GraphBatch& b, const std::vector<ScheduleStep>& steps) {
  GraphTensors g;
  g.num_cloth = b.num_cloth;
  g.num_nodes = b.num_nodes;
  g.node_features = float_tensor(b.node_features, b.num_nodes, b.node_width);
  g.node_type = long_tensor(b.node_type);
  g.node_level = long_tensor(b.node_level);
  g.levels.resize(b.levels.size());
  for (size_t l = 0; l < b.levels.size(); ++l) {
    g.levels[l] = edge_tensors(b.levels[l], kEdgeFeatures);
  }
  g.body = edge_tensors(b.body, kBodyEdgeFeatures);
  const std::int64_t pairs = b.num_body_pairs();
  std::map<std::vector<int>, torch::Tensor> by_levels;
  std::vector<std::int64_t> subset;
  for (const ScheduleStep& s : steps) {
    auto it = by_levels.find(s.body_levels);
    if (it == by_levels.end()) {
      body_pairs_on_levels(b, s.body_levels, &subset);
      const torch::Tensor p = long_tensor(subset);
      it = by_levels.emplace(s.body_levels, torch::cat({p, p + pairs})).first;
    }
    g.body_rows.push_back(it->second);
  }
  g.x_curr = float_tensor(b.x_curr, b.num_cloth, 3);
  g.x_prev = float_tensor(b.x_prev, b.num_cloth, 3);
  g.pin_target = float_tensor(b.pin_target, b.num_cloth, 3);
  std::vector<std::int64_t> pinned(b.pinned.begin(), b.pinned.end());
  g.pinned = long_tensor(pinned).to(torch::kBool).reshape({b.num_cloth, 1});
  return g;
}

MlpImpl::MlpImpl(std::int64_t in, std::int64_t hidden, int hidden_layers, std::int64_t out,
                 bool layer_norm) {
  std::int64_t width = in;
  for (int i = 0; i <= hidden_layers; ++i) {
    const std::int64_t next = i == hidden_layers ? out : hidden;
    linears_.push_back(register_module(fmt::format("linear{}", i), torch::nn::Linear(width, next)));
    width = next;
  }
  if (layer_norm) {
    norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({out})));
  }
}

torch::Tensor MlpImpl::forward_from_first(const torch::Tensor& first_preactivation) {
  torch::Tensor h = first_preactivation;
  for (size_t i = 1; i < linears_.size(); ++i) h = linears_[i]->forward(torch::relu(h));
  return norm_ ? norm_->forward(h) : h;
}

torch::Tensor MlpImpl::forward(const torch::Tensor& x) {
  return forward_from_first(linears_.front()->forward(x));
}

HoodNetworkImpl::HoodNetworkImpl(const NetworkConfig& config) : config_(config) {
  config_.validate("HoodNetwork");
  steps_ = config_.steps();
  used_levels_ = schedule_levels(steps_);
  const std::int64_t latent = config_.latent_size;
  const int hidden = config_.mlp_hidden_layers;
  const auto mlp = [&](std::int64_t in, std::int64_t out, bool norm) {
    return Mlp(in, latent, hidden, out, norm);
  };

  auto embedding = register_module("embedding", std::make_shared<torch::nn::Module>());
  type_embedding_ =
      embedding->register_module("node_type", std::make_shared<torch::nn::Module>())
          ->register_parameter("weight",
                               torch::randn({kNumNodeTypes, config_.node_type_embedding_size}));
  level_embedding_ =
      embedding->register_module("level", std::make_shared<torch::nn::Module>())
          ->register_parameter("weight",
                               torch::randn({config_.num_levels(), config_.level_embedding_size}));
  auto encoder = register_module("encoder", std::make_shared<torch::nn::Module>());
  node_encoder_ = encoder->register_module("node", mlp(config_.node_input_size(), latent, true));
  for (int l : used_levels_) {
    edge_encoders_.emplace(
        l, encoder->register_module(fmt::format("edge{}", l), mlp(kEdgeFeatures, latent, true)));
  }
  body_encoder_ = encoder->register_module("body_edge", mlp(kBodyEdgeFeatures, latent, true));
  for (size_t k = 0; k < steps_.size(); ++k) {
    auto holder = register_module(fmt::format("block{}", k), std::make_shared<torch::nn::Module>());
    Block b;
    b.levels = steps_[k].levels;
    for (int l : b.levels) {
      b.edge.push_back(
          holder->register_module(fmt::format("edge{}", l), mlp(3 * latent, latent, true)));
    }
    b.body = holder->register_module("body_edge", mlp(3 * latent, latent, true));
    const std::int64_t node_in = latent * (2 + static_cast<std::int64_t>(b.levels.size()));
    b.node = holder->register_module("node", mlp(node_in, latent, true));
    blocks_.push_back(std::move(b));
  }
  decoder_ = register_module("decoder", mlp(latent, 3, false));
}

torch::Tensor HoodNetworkImpl::edge_update(Mlp& mlp, const torch::Tensor& v,
                                           const torch::Tensor& senders,
                                           const torch::Tensor& receivers,
                                           const torch::Tensor& e) const {
  const std::int64_t latent = config_.latent_size;
  const torch::Tensor& w = mlp->first()->weight;  // [H, 3 latent] over [v_dst, v_src, e]
  const torch::Tensor& bias = mlp->first()->bias;
  const std::int64_t h = w.size(0);
  // One projection of every node by W_dst and W_src: [N, 2H].
  const torch::Tensor proj =
      torch::matmul(v, torch::cat({w.narrow(1, 0, latent), w.narrow(1, latent, latent)}, 0).t());
  const torch::Tensor pre = proj.narrow(1, 0, h).index_select(0, receivers) +
                            proj.narrow(1, h, h).index_select(0, senders) +
                            torch::addmm(bias, e, w.narrow(1, 2 * latent, latent).t());
  return mlp->forward_from_first(pre);
}

torch::Tensor HoodNetworkImpl::forward(const GraphTensors& g) {
  if (static_cast<int>(g.body_rows.size()) != static_cast<int>(blocks_.size())) {
    throw ModelError(
        fmt::format("HoodNetwork: the graph was prepared for {} steps, the network "
                    "has {}",
                    g.body_rows.size(), blocks_.size()));
  }
  const torch::Tensor& f = g.node_features;
  const torch::Tensor node_in = torch::cat(
      {f.narrow(1, 0, 3), renormalised(type_embedding_).index_select(0, g.node_type),
       renormalised(level_embedding_).index_select(0, g.node_level), f.narrow(1, 3, f.size(1) - 3)},
      1);
  torch::Tensor v = node_encoder_(node_in);
  std::map<int, torch::Tensor> e;
  for (int l : used_levels_) e[l] = edge_encoders_.at(l)(g.levels.at(l).features);
  torch::Tensor eb = body_encoder_(g.body.features);
  const std::int64_t latent = config_.latent_size;

  for (size_t k = 0; k < blocks_.size(); ++k) {
    Block& b = blocks_[k];
    const torch::Tensor& rows = g.body_rows[k];
    const torch::Tensor bs = g.body.senders.index_select(0, rows);
    const torch::Tensor br = g.body.receivers.index_select(0, rows);
    const torch::Tensor body_msg = edge_update(b.body, v, bs, br, eb.index_select(0, rows));
    std::vector<torch::Tensor> level_msg;
    std::vector<torch::Tensor> node_inputs{
        v, torch::zeros({g.num_nodes, latent}, v.options()).index_add(0, br, body_msg)};
    for (size_t i = 0; i < b.levels.size(); ++i) {
      const EdgeTensors& es = g.levels.at(b.levels[i]);
      level_msg.push_back(edge_update(b.edge[i], v, es.senders, es.receivers, e[b.levels[i]]));
      node_inputs.push_back(torch::zeros({g.num_nodes, latent}, v.options())
                                .index_add(0, es.receivers, level_msg[i]));
    }
    v = v + b.node(torch::cat(node_inputs, 1));
    for (size_t i = 0; i < b.levels.size(); ++i) e[b.levels[i]] = e[b.levels[i]] + level_msg[i];
    eb = eb.index_add(0, rows, body_msg);
  }
  return decoder_(v.narrow(0, 0, g.num_cloth));
}

torch::Tensor integrate(const GraphTensors& g, const torch::Tensor& output,
                        const FeatureNormalizer& n) {
  std::vector<float> mean, std;
  for (double m : n.mean()) mean.push_back(static_cast<float>(m));
  for (double s : n.stddev()) std.push_back(static_cast<float>(s));
  const torch::Tensor a = output * torch::tensor(std) + torch::tensor(mean);
  const torch::Tensor x = 2.0 * g.x_curr - g.x_prev + a;
  return torch::where(g.pinned, g.pin_target, x);
}

ModelData export_model(const HoodNetwork& network, const Normalizers& normalizers,
                       std::map<std::string, std::string> metadata) {
  ModelData m;
  m.config = network->config();
  m.normalizers = normalizers;
  m.metadata = std::move(metadata);
  for (const auto& item : network->named_parameters(true)) {
    const torch::Tensor t = item.value().detach().to(torch::kFloat32).contiguous();
    std::vector<float> values(static_cast<size_t>(t.numel()));
    if (!values.empty()) std::memcpy(values.data(), t.data_ptr<float>(), values.size() * 4);
    m.parameters[item.key()] = Tensor::from_f32(t.sizes().vec(), values);
  }
  return m;
}

void import_weights(const ModelData& model, HoodNetwork& network) {
  if (model.config.to_json() != network->config().to_json()) {
    throw ModelError(
        fmt::format("import_weights: the model's config {} differs from the "
                    "network's {}",
                    model.config.to_json(), network->config().to_json()));
  }
  torch::NoGradGuard no_grad;
  for (auto& item : network->named_parameters(true)) {
    const auto it = model.parameters.find(item.key());
    if (it == model.parameters.end()) {
      throw ModelError(fmt::format("import_weights: parameter '{}' is missing", item.key()));
    }
    const std::vector<float> values = it->second.to_f32(item.key());
    if (it->second.shape != item.value().sizes().vec()) {
      throw ModelError(
          fmt::format("import_weights: parameter '{}' has the wrong shape", item.key()));
    }
    item.value().copy_(
        torch::from_blob(const_cast<float*>(values.data()), item.value().sizes(), torch::kFloat32));
  }
}

NetworkPredictor::NetworkPredictor(const ModelData& model)
    : network_(HoodNetwork(model.config)), normalizers_(model.normalizers), builder_(model.config) {
  if (!normalizers_.frozen()) {
    throw ModelError(
        "NetworkPredictor: the model's normalisers are not frozen (it was saved "
        "during the warm-up)");
  }
  import_weights(model, network_);
  network_->eval();
}

std::vector<Points> NetworkPredictor::predict(const std::vector<GarmentStepInput>& inputs) {
  builder_.begin(&batch_);
  for (const GarmentStepInput& in : inputs) builder_.add(in, &batch_);
  builder_.finish(&batch_);
  normalize_batch(normalizers_, &batch_);
  torch::NoGradGuard no_grad;
  const GraphTensors g = to_tensors(batch_, network_->steps());
  const torch::Tensor x = integrate(g, network_->forward(g), normalizers_.output);
  std::vector<Points> out;
  for (int i = 0; i < batch_.num_garments(); ++i) {
    const int off = batch_.cloth_offset[i], n = batch_.cloth_offset[i + 1] - off;
    out.push_back(tensor_points(x.narrow(0, off, n)));
  }
  return out;
}

}  // namespace hood_cloth
