// A small random HOOD network (model_file.h) for tests that need a model file: no training, so
// no test depends on a trained model. Parameters are small uniform values (1/sqrt(fan_in)
// scale, LayerNorm weights near 1); the normalisers are frozen with plausible statistics of a
// garment near a body at 30 Hz, so that the features a test scene produces stay of order 1.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "hood_cloth/model/model_file.h"

namespace hood_cloth::testing {

/// A small network configuration: latent 16, 2 coarse levels, a 6-step U schedule.
inline NetworkConfig small_network_config() {
  NetworkConfig c;
  c.latent_size = 16;
  c.mlp_hidden_layers = 2;
  c.num_coarse_levels = 2;
  c.schedule = "f,c0|d:c0,c1|d:c1|u:c0,c1|u:f,c0|f";
  return c;
}

/// A frozen normaliser with the given per-column means and standard deviations (1000 rows).
inline FeatureNormalizer frozen_normalizer(const std::vector<double>& mean,
                                           const std::vector<double>& stddev) {
  const double count = 1000;
  std::vector<double> sum(mean.size()), sum_squares(mean.size());
  for (size_t i = 0; i < mean.size(); ++i) {
    sum[i] = count * mean[i];
    sum_squares[i] = count * (stddev[i] * stddev[i] + mean[i] * mean[i]);
  }
  return FeatureNormalizer::from_sums(static_cast<int>(mean.size()), count, std::move(sum),
                                      std::move(sum_squares), true);
}

/// A random model of `config` (seeded), normalisers frozen (see the top of this file).
inline ModelData random_model(const NetworkConfig& config, unsigned seed = 1) {
  ModelData m;
  m.config = config;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const auto& [name, shape] : parameter_shapes(config)) {
    std::int64_t numel = 1;
    for (std::int64_t s : shape) numel *= s;
    const bool norm_weight = name.find(".norm.weight") != std::string::npos;
    const double fan_in = shape.size() == 2 ? static_cast<double>(shape[1]) : 1.0;
    std::vector<float> values(static_cast<size_t>(numel));
    for (float& v : values) {
      v = norm_weight ? 1.0f + 0.2f * u(rng) : static_cast<float>(u(rng) / std::sqrt(fan_in));
    }
    m.parameters[name] = Tensor::from_f32(shape, values);
  }
  m.normalizers = Normalizers::for_config(config);
  const double dt = 1.0 / 30.0;
  // Nodes: velocity (m per frame), unit normal, dt (s), log(mass) (log kg).
  m.normalizers.node = frozen_normalizer({0, 0, 0, 0, 0, 0.3, dt, -10.0},
                                         {3e-3, 3e-3, 3e-3, 0.5, 0.5, 0.5, 0.01, 2});
  // Garment edges of level l: x_src - x_dst and its norm at t, the same at rest, dt; coarse
  // edges are longer.
  for (size_t l = 0; l < m.normalizers.edge.size(); ++l) {
    const double len = 0.02 * std::pow(2.0, static_cast<double>(l));
    m.normalizers.edge[l] =
        frozen_normalizer({0, 0, 0, len, 0, 0, 0, len, dt},
                          {len, len, len, 0.5 * len, len, len, len, 0.5 * len, 0.01});
  }
  // Body edges: cloth - body at t and at t+1 with their norms (within 3 cm), dt.
  m.normalizers.body_edge =
      frozen_normalizer({0, 0, 0.005, 0.015, 0, 0, 0.005, 0.015, dt},
                        {0.01, 0.01, 0.01, 0.008, 0.01, 0.01, 0.01, 0.008, 0.01});
  // Accelerations (m per frame^2): about gravity's 9.81 / 900 downwards.
  m.normalizers.output = frozen_normalizer({0, 0, -0.005}, {0.002, 0.002, 0.004});
  m.metadata["test"] = "random model";
  return m;
}

}  // namespace hood_cloth::testing
