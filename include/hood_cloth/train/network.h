// HOOD's hierarchical graph network in libtorch (method doc section 3): encoders, message passing
// on the configured schedule with the first layer of every edge MLP split into per-node and
// per-edge parts, decoder, integration, and conversion to and from the model file.
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "hood_cloth/model/graph_inputs.h"
#include "hood_cloth/model/model_file.h"

namespace hood_cloth {

/// One edge set as tensors: senders and receivers [E] (int64), features [E, width] (float).
struct EdgeTensors {
  torch::Tensor senders, receivers, features;
};

/// A GraphBatch (normalised) as tensors, plus the rows of the body edges that take part in each
/// schedule step.
struct GraphTensors {
  std::int64_t num_cloth = 0, num_nodes = 0;
  torch::Tensor node_features;          ///< [num_nodes, node_width]
  torch::Tensor node_type, node_level;  ///< [num_nodes] int64
  std::vector<EdgeTensors> levels;      ///< per hierarchy level (undefined when unused)
  EdgeTensors body;                     ///< 2P directed body edges
  /// Per schedule step: rows of `body` that take part (both directions), int64.
  std::vector<torch::Tensor> body_rows;
  /// Integration inputs, [num_cloth, 3] float, and the pinned mask [num_cloth, 1] bool.
  torch::Tensor x_curr, x_prev, pin_target, pinned;
};

/// Copies the arrays of `batch` into tensors (float32 / int64) for a network with schedule
/// `steps`. The batch's features should be normalised already (normalize_batch()).
GraphTensors to_tensors(const GraphBatch& batch, const std::vector<ScheduleStep>& steps);

/// Linear -> ReLU -> (Linear -> ReLU) x (hidden_layers - 1) -> Linear -> optional LayerNorm,
/// with parameters named linear{i} and norm (model_file.h).
class MlpImpl : public torch::nn::Module {
 public:
  MlpImpl(std::int64_t in, std::int64_t hidden, int hidden_layers, std::int64_t out,
          bool layer_norm);
  /// [rows, in] -> [rows, out].
  torch::Tensor forward(const torch::Tensor& x);
  /// The MLP given the first layer's pre-activation (x W0^T + b0) instead of x: lets edge MLPs
  /// assemble it from per-node projections.
  torch::Tensor forward_from_first(const torch::Tensor& first_preactivation);
  torch::nn::Linear& first() { return linears_.front(); }

 private:
  std::vector<torch::nn::Linear> linears_;
  torch::nn::LayerNorm norm_{nullptr};
};
TORCH_MODULE(Mlp);

/// The network. Parameters are named exactly as parameter_shapes(config) lists them.
class HoodNetworkImpl : public torch::nn::Module {
 public:
  /// Builds a randomly initialised network (torch's default initialisation). Throws ModelError
  /// when `config` is invalid.
  explicit HoodNetworkImpl(const NetworkConfig& config);
  /// The decoder's standardised output for every cloth node, [num_cloth, 3].
  torch::Tensor forward(const GraphTensors& graph);
  /// The configuration it was built with, and its parsed schedule.
  const NetworkConfig& config() const { return config_; }
  const std::vector<ScheduleStep>& steps() const { return steps_; }

 private:
  struct Block {
    std::vector<int> levels;
    std::vector<Mlp> edge;  // one per level of the step
    Mlp body{nullptr}, node{nullptr};
  };
  // e' = MLP([v_dst, v_src, e]) with the first layer split: W v_dst and W v_src come from one
  // projection of every node, gathered per edge.
  torch::Tensor edge_update(Mlp& mlp, const torch::Tensor& v, const torch::Tensor& senders,
                            const torch::Tensor& receivers, const torch::Tensor& e) const;

  NetworkConfig config_;
  std::vector<ScheduleStep> steps_;
  std::vector<int> used_levels_;
  torch::Tensor type_embedding_, level_embedding_;
  Mlp node_encoder_{nullptr}, body_encoder_{nullptr}, decoder_{nullptr};
  std::map<int, Mlp> edge_encoders_;
  std::vector<Block> blocks_;
};
TORCH_MODULE(HoodNetwork);

/// Next positions [num_cloth, 3] (m): a = output * std + mean of the output normaliser
/// (m per frame^2), x_{t+1} = 2 x_t - x_{t-1} + a; pinned rows are their targets.
torch::Tensor integrate(const GraphTensors& graph, const torch::Tensor& output,
                        const FeatureNormalizer& output_normalizer);

/// Inference with a trained network (no gradient): graph building, normalisation, forward and
/// integration for a batch of garments. Keeps its buffers between calls.
class NetworkPredictor {
 public:
  /// Builds the network of `model` and copies its weights. Throws ModelError on a model whose
  /// normalisers are not frozen (it was exported before the warm-up ended) or that does not
  /// match its own config.
  explicit NetworkPredictor(const ModelData& model);
  /// Next positions (m) of every garment of `inputs`, predicted as one batch; one N_i x 3
  /// array per input, pinned rows at their targets. Throws ModelError on invalid inputs.
  std::vector<Points> predict(const std::vector<GarmentStepInput>& inputs);
  /// The model's network configuration.
  const NetworkConfig& config() const { return network_->config(); }

 private:
  HoodNetwork network_{nullptr};
  Normalizers normalizers_;
  GraphBuilder builder_;
  GraphBatch batch_;
};

/// The network's weights and the normalisers as a model file's content.
ModelData export_model(const HoodNetwork& network, const Normalizers& normalizers,
                       std::map<std::string, std::string> metadata = {});
/// Copies the weights of `model` into `network` (built with the same config). Throws ModelError
/// when the configs differ or a parameter is missing or misshapen.
void import_weights(const ModelData& model, HoodNetwork& network);

}  // namespace hood_cloth
