// A trained HOOD network as one safetensors file: the network configuration and schedule (in the
// metadata), the weights, the frozen normaliser statistics, and free-form training metadata.
// The contract between the libtorch trainer (which writes it) and the inference engine (which
// reads it): parameter_shapes() names every weight.
//
// Parameter naming. An MLP called P with hidden width H = latent_size, hidden layers K and output
// width O holds P.linear{i}.weight ([out_i, in_i], y = x W^T + b) and P.linear{i}.bias for
// i = 0..K (widths in, H x K, O; ReLU between them), and, with a LayerNorm at its end,
// P.norm.weight and P.norm.bias ([O], eps 1e-5). The network:
//   embedding.node_type [4, node_type_embedding_size], embedding.level [levels,
//   level_embedding_size] (rows are scaled to norm <= 1 before use, as HOOD's max_norm = 1);
//   encoder.node (in node_input_size), encoder.edge{l} (in 12) for every level l the schedule
//   uses, encoder.body_edge (in 9), each to latent_size with LayerNorm;
//   block{k}.edge{l} for each level l of step k and block{k}.body_edge (in 3 latent: [v_dst,
//   v_src, e]), block{k}.node (in latent (2 + levels of step k): [v, sum of body messages, sum of
//   messages of each level in step order]), with LayerNorm;
//   decoder (in latent, out 3, no LayerNorm).
// Normalisers: normalizer.{node, edge{l}, body_edge, output}.{mean, std} (F32, what inference
// applies) and .{count, sum, sum_squares} (F64, the accumulators).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hood_cloth/model/network_config.h"
#include "hood_cloth/model/normalizer.h"
#include "hood_cloth/model/safetensors.h"

namespace hood_cloth {

/// Everything a trained network consists of.
struct ModelData {
  NetworkConfig config;
  Normalizers normalizers;
  /// F32 tensors named and shaped as parameter_shapes(config).
  std::map<std::string, Tensor> parameters;
  /// Free-form strings stored with the model (training configuration, iteration, ...); keys
  /// must not start with "hood." (reserved for the format's own entries).
  std::map<std::string, std::string> metadata;
};

/// The name and shape of every parameter of a network of `config` (see the top of this file).
/// Throws ModelError when `config` is invalid.
std::map<std::string, std::vector<std::int64_t>> parameter_shapes(const NetworkConfig& config);

/// The model as safetensors content. Throws ModelError when a parameter is missing, extra,
/// misshapen or not F32, a normaliser does not fit the config, or a metadata key is reserved.
TensorFile model_to_tensors(const ModelData& model);
/// The model stored in `file`; `name` (the path) is used in messages. Throws ModelError naming
/// it when the format marker or version is wrong, the config does not parse or validate, or a
/// parameter or normaliser tensor is missing, extra, misshapen or of the wrong dtype.
ModelData model_from_tensors(const TensorFile& file, const std::string& name);

/// Writes the model atomically to `path` (see write_safetensors). Throws ModelError or
/// SafetensorsError naming `path`.
void save_model(const ModelData& model, const std::string& path);
/// Reads a model written by save_model(). Throws SafetensorsError / ModelError naming `path`.
ModelData load_model(const std::string& path);

}  // namespace hood_cloth
