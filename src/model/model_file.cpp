#include "hood_cloth/model/model_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace hood_cloth {
namespace {

constexpr const char* kFormatKey = "hood.format";
constexpr const char* kFormat = "hood_cloth.model";
constexpr const char* kVersionKey = "hood.format_version";
constexpr const char* kVersion = "1";
constexpr const char* kConfigKey = "hood.network_config";
constexpr const char* kScheduleKey = "hood.schedule";
constexpr const char* kFrozenKey = "hood.normalizers_frozen";

using Shapes = std::map<std::string, std::vector<std::int64_t>>;

void add_mlp(Shapes& shapes, const std::string& prefix, std::int64_t in, std::int64_t out,
             const NetworkConfig& c, bool layer_norm) {
  std::int64_t width = in;
  for (int i = 0; i <= c.mlp_hidden_layers; ++i) {
    const std::int64_t next = i == c.mlp_hidden_layers ? out : c.latent_size;
    shapes[fmt::format("{}.linear{}.weight", prefix, i)] = {next, width};
    shapes[fmt::format("{}.linear{}.bias", prefix, i)] = {next};
    width = next;
  }
  if (layer_norm) {
    shapes[prefix + ".norm.weight"] = {out};
    shapes[prefix + ".norm.bias"] = {out};
  }
}

// Name -> normaliser of `n` (edge normalisers as edge{l}).
std::vector<std::pair<std::string, const FeatureNormalizer*>> named(const Normalizers& n) {
  std::vector<std::pair<std::string, const FeatureNormalizer*>> out{{"node", &n.node}};
  for (size_t l = 0; l < n.edge.size(); ++l) out.emplace_back(fmt::format("edge{}", l), &n.edge[l]);
  out.emplace_back("body_edge", &n.body_edge);
  out.emplace_back("output", &n.output);
  return out;
}

const Tensor& require(const TensorFile& file, const std::string& key, DType dtype,
                      const std::vector<std::int64_t>& shape, const std::string& name) {
  const auto it = file.tensors.find(key);
  if (it == file.tensors.end()) {
    throw ModelError(fmt::format("model '{}': tensor '{}' is missing", name, key));
  }
  const Tensor& t = it->second;
  if (t.dtype != dtype || t.shape != shape) {
    throw ModelError(fmt::format("model '{}': tensor '{}' is {} [{}], expected {} [{}]", name, key,
                                 dtype_name(t.dtype), fmt::join(t.shape, ", "), dtype_name(dtype),
                                 fmt::join(shape, ", ")));
  }
  return t;
}

}  // namespace

Shapes parameter_shapes(const NetworkConfig& c) {
  c.validate("parameter_shapes");
  const std::vector<ScheduleStep> steps = c.steps();
  const std::int64_t latent = c.latent_size;
  Shapes s;
  s["embedding.node_type.weight"] = {kNumNodeTypes, c.node_type_embedding_size};
  s["embedding.level.weight"] = {c.num_levels(), c.level_embedding_size};
  add_mlp(s, "encoder.node", c.node_input_size(), latent, c, true);
  for (int l : schedule_levels(steps)) {
    add_mlp(s, fmt::format("encoder.edge{}", l), kEdgeFeatures, latent, c, true);
  }
  add_mlp(s, "encoder.body_edge", kBodyEdgeFeatures, latent, c, true);
  for (size_t k = 0; k < steps.size(); ++k) {
    for (int l : steps[k].levels) {
      add_mlp(s, fmt::format("block{}.edge{}", k, l), 3 * latent, latent, c, true);
    }
    add_mlp(s, fmt::format("block{}.body_edge", k), 3 * latent, latent, c, true);
    const std::int64_t node_in = latent * (2 + static_cast<std::int64_t>(steps[k].levels.size()));
    add_mlp(s, fmt::format("block{}.node", k), node_in, latent, c, true);
  }
  add_mlp(s, "decoder", latent, 3, c, false);
  return s;
}

TensorFile model_to_tensors(const ModelData& model) {
  const NetworkConfig& c = model.config;
  const Shapes shapes = parameter_shapes(c);
  TensorFile file;
  for (const auto& [key, value] : model.metadata) {
    if (key.rfind("hood.", 0) == 0) {
      throw ModelError(fmt::format("model metadata key '{}' is reserved", key));
    }
    file.metadata[key] = value;
  }
  file.metadata[kFormatKey] = kFormat;
  file.metadata[kVersionKey] = kVersion;
  file.metadata[kConfigKey] = c.to_json();
  file.metadata[kScheduleKey] = c.schedule;
  file.metadata[kFrozenKey] = model.normalizers.frozen() ? "true" : "false";

  for (const auto& [key, shape] : shapes) {
    const auto it = model.parameters.find(key);
    if (it == model.parameters.end()) {
      throw ModelError(fmt::format("model_to_tensors: parameter '{}' is missing", key));
    }
    if (it->second.dtype != DType::kF32 || it->second.shape != shape) {
      throw ModelError(fmt::format("model_to_tensors: parameter '{}' is {} [{}], expected F32 [{}]",
                                   key, dtype_name(it->second.dtype),
                                   fmt::join(it->second.shape, ", "), fmt::join(shape, ", ")));
    }
    file.tensors[key] = it->second;
  }
  for (const auto& [key, t] : model.parameters) {
    if (shapes.count(key) == 0) {
      throw ModelError(fmt::format("model_to_tensors: unexpected parameter '{}'", key));
    }
  }
  if (static_cast<int>(model.normalizers.edge.size()) != c.num_levels()) {
    throw ModelError(fmt::format("model_to_tensors: {} edge normalisers for {} levels",
                                 model.normalizers.edge.size(), c.num_levels()));
  }
  for (const auto& [key, n] : named(model.normalizers)) {
    const std::string p = "normalizer." + key;
    const std::int64_t size = n->size();
    std::vector<float> mean, std;
    for (double v : n->mean()) mean.push_back(static_cast<float>(v));
    for (double v : n->stddev()) std.push_back(static_cast<float>(v));
    file.tensors[p + ".mean"] = Tensor::from_f32({size}, mean);
    file.tensors[p + ".std"] = Tensor::from_f32({size}, std);
    file.tensors[p + ".count"] = Tensor::from_f64({1}, {n->count()});
    file.tensors[p + ".sum"] = Tensor::from_f64({size}, n->sum());
    file.tensors[p + ".sum_squares"] = Tensor::from_f64({size}, n->sum_squares());
  }
  return file;
}

ModelData model_from_tensors(const TensorFile& file, const std::string& name) {
  const auto meta = [&](const char* key) -> const std::string& {
    const auto it = file.metadata.find(key);
    if (it == file.metadata.end()) {
      throw ModelError(
          fmt::format("model '{}': metadata '{}' is missing (not a hood_cloth model?)", name, key));
    }
    return it->second;
  };
  if (meta(kFormatKey) != kFormat) {
    throw ModelError(
        fmt::format("model '{}': format '{}', expected '{}'", name, meta(kFormatKey), kFormat));
  }
  if (meta(kVersionKey) != kVersion) {
    throw ModelError(fmt::format("model '{}': format version '{}', this build reads '{}'", name,
                                 meta(kVersionKey), kVersion));
  }
  ModelData model;
  model.config = NetworkConfig::from_json(meta(kConfigKey), fmt::format("model '{}'", name));
  if (meta(kScheduleKey) != model.config.schedule) {
    throw ModelError(
        fmt::format("model '{}': schedule metadata '{}' differs from the config's '{}'", name,
                    meta(kScheduleKey), model.config.schedule));
  }
  const bool frozen = meta(kFrozenKey) == "true";
  for (const auto& [key, value] : file.metadata) {
    if (key.rfind("hood.", 0) != 0) model.metadata[key] = value;
  }
  const Shapes shapes = parameter_shapes(model.config);
  for (const auto& [key, shape] : shapes) {
    model.parameters[key] = require(file, key, DType::kF32, shape, name);
  }
  model.normalizers = Normalizers::for_config(model.config);
  size_t expected = shapes.size();
  const auto restore = [&](const std::string& key, FeatureNormalizer* n) {
    const std::string p = "normalizer." + key;
    const std::int64_t size = n->size();
    require(file, p + ".mean", DType::kF32, {size}, name);
    require(file, p + ".std", DType::kF32, {size}, name);
    const double count = require(file, p + ".count", DType::kF64, {1}, name).to_f64(p)[0];
    std::vector<double> sum = require(file, p + ".sum", DType::kF64, {size}, name).to_f64(p);
    std::vector<double> sq = require(file, p + ".sum_squares", DType::kF64, {size}, name).to_f64(p);
    try {
      *n = FeatureNormalizer::from_sums(static_cast<int>(size), count, std::move(sum),
                                        std::move(sq), frozen);
    } catch (const ModelError& e) {
      throw ModelError(fmt::format("model '{}': {}: {}", name, p, e.what()));
    }
    expected += 5;
  };
  restore("node", &model.normalizers.node);
  for (size_t l = 0; l < model.normalizers.edge.size(); ++l) {
    restore(fmt::format("edge{}", l), &model.normalizers.edge[l]);
  }
  restore("body_edge", &model.normalizers.body_edge);
  restore("output", &model.normalizers.output);
  if (file.tensors.size() != expected) {
    for (const auto& [key, t] : file.tensors) {
      if (shapes.count(key) == 0 && key.rfind("normalizer.", 0) != 0) {
        throw ModelError(fmt::format("model '{}': unexpected tensor '{}'", name, key));
      }
    }
    throw ModelError(
        fmt::format("model '{}': {} tensors, expected {}", name, file.tensors.size(), expected));
  }
  return model;
}

void save_model(const ModelData& model, const std::string& path) {
  TensorFile file;
  try {
    file = model_to_tensors(model);
  } catch (const ModelError& e) {
    throw ModelError(fmt::format("save_model('{}'): {}", path, e.what()));
  }
  write_safetensors(file, path);
}

ModelData load_model(const std::string& path) {
  return model_from_tensors(read_safetensors(path), path);
}

}  // namespace hood_cloth
