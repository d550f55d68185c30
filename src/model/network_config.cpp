#include "hood_cloth/model/network_config.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace hood_cloth {
namespace {

using nlohmann::json;

void require_range(const std::string& where, const char* field, double lo, double hi) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo > 0.0 && hi > lo)) {
    throw ModelError(fmt::format("{}: material_range.{} must satisfy 0 < min < max, got [{}, {}]",
                                 where, field, lo, hi));
  }
}

}  // namespace

std::vector<ScheduleStep> NetworkConfig::steps() const {
  return parse_schedule(schedule, num_levels());
}

void NetworkConfig::validate(const std::string& where) const {
  const auto positive = [&](int value, const char* field) {
    if (value < 1)
      throw ModelError(fmt::format("{}: {} must be >= 1, got {}", where, field, value));
  };
  positive(latent_size, "latent_size");
  positive(mlp_hidden_layers, "mlp_hidden_layers");
  positive(node_type_embedding_size, "node_type_embedding_size");
  positive(level_embedding_size, "level_embedding_size");
  if (num_coarse_levels < 0 || num_coarse_levels > 8) {
    throw ModelError(
        fmt::format("{}: num_coarse_levels must be in [0, 8], got {}", where, num_coarse_levels));
  }
  if (!std::isfinite(body_edge_radius) || body_edge_radius <= 0.0) {
    throw ModelError(fmt::format("{}: body_edge_radius must be finite and > 0 m, got {}", where,
                                 body_edge_radius));
  }
  const MaterialRange& r = material_range;
  require_range(where, "bending", r.bending_min, r.bending_max);
  require_range(where, "mu", r.mu_min, r.mu_max);
  require_range(where, "lambda", r.lambda_min, r.lambda_max);
  require_range(where, "area_density", r.area_density_min, r.area_density_max);
  try {
    steps();
  } catch (const ModelError& e) {
    throw ModelError(fmt::format("{}: {}", where, e.what()));
  }
}

std::string NetworkConfig::to_json() const {
  const MaterialRange& r = material_range;
  json j{{"latent_size", latent_size},
         {"mlp_hidden_layers", mlp_hidden_layers},
         {"num_coarse_levels", num_coarse_levels},
         {"schedule", schedule},
         {"node_type_embedding_size", node_type_embedding_size},
         {"level_embedding_size", level_embedding_size},
         {"body_edge_radius", body_edge_radius},
         {"material_range",
          {{"area_density_min", r.area_density_min},
           {"area_density_max", r.area_density_max},
           {"mu_min", r.mu_min},
           {"mu_max", r.mu_max},
           {"lambda_min", r.lambda_min},
           {"lambda_max", r.lambda_max},
           {"bending_min", r.bending_min},
           {"bending_max", r.bending_max}}}};
  return j.dump();
}

NetworkConfig NetworkConfig::from_json(const std::string& text, const std::string& where) {
  NetworkConfig c;
  try {
    const json j = json::parse(text);
    c.latent_size = j.at("latent_size").get<int>();
    c.mlp_hidden_layers = j.at("mlp_hidden_layers").get<int>();
    c.num_coarse_levels = j.at("num_coarse_levels").get<int>();
    c.schedule = j.at("schedule").get<std::string>();
    c.node_type_embedding_size = j.at("node_type_embedding_size").get<int>();
    c.level_embedding_size = j.at("level_embedding_size").get<int>();
    c.body_edge_radius = j.at("body_edge_radius").get<double>();
    const json& r = j.at("material_range");
    c.material_range.area_density_min = r.at("area_density_min").get<double>();
    c.material_range.area_density_max = r.at("area_density_max").get<double>();
    c.material_range.mu_min = r.at("mu_min").get<double>();
    c.material_range.mu_max = r.at("mu_max").get<double>();
    c.material_range.lambda_min = r.at("lambda_min").get<double>();
    c.material_range.lambda_max = r.at("lambda_max").get<double>();
    c.material_range.bending_min = r.at("bending_min").get<double>();
    c.material_range.bending_max = r.at("bending_max").get<double>();
  } catch (const json::exception& e) {
    throw ModelError(fmt::format("{}: network config JSON: {}", where, e.what()));
  }
  c.validate(where);
  return c;
}

std::array<float, 3> material_features(const Material& m, const MaterialRange& r) {
  const auto log_unit = [](double v, double lo, double hi) {
    return static_cast<float>((std::log(v) - std::log(lo)) / (std::log(hi) - std::log(lo)));
  };
  return {log_unit(m.bending, r.bending_min, r.bending_max), log_unit(m.mu, r.mu_min, r.mu_max),
          static_cast<float>((m.lambda - r.lambda_min) / (r.lambda_max - r.lambda_min))};
}

}  // namespace hood_cloth
