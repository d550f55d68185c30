#include "hood_cloth/model/network_config.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>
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

// An integer field of `j`: get<int>() converts a float such as 1e20 with undefined behaviour.
int read_int(const json& j, const char* key) {
  const json& v = j.at(key);
  bool ok = v.is_number_integer();
  if (ok && v.is_number_unsigned()) {
    ok = v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<int>::max());
  } else if (ok) {
    const auto s = v.get<std::int64_t>();
    ok = s >= std::numeric_limits<int>::min() && s <= std::numeric_limits<int>::max();
  }
  if (!ok) {
    // Not dump(): it recurses, and the value may be deeply nested.
    throw ModelError(fmt::format("'{}' is {}, not an integer in the range of int", key,
                                 v.is_primitive() ? v.dump() : std::string("a ") + v.type_name()));
  }
  return v.get<int>();
}

}  // namespace

std::vector<ScheduleStep> NetworkConfig::steps() const {
  return parse_schedule(schedule, num_levels());
}

void NetworkConfig::validate(const std::string& where) const {
  // The upper limits keep a lying model file from asking for absurd shapes (and the sums of
  // sizes, such as node_input_size(), far from overflowing int).
  const auto size = [&](int value, const char* field, int max) {
    if (value < 1 || value > max) {
      throw ModelError(fmt::format("{}: {} must be in [1, {}], got {}", where, field, max, value));
    }
  };
  size(latent_size, "latent_size", kMaxNetworkWidth);
  size(mlp_hidden_layers, "mlp_hidden_layers", kMaxHiddenLayers);
  size(node_type_embedding_size, "node_type_embedding_size", kMaxNetworkWidth);
  size(level_embedding_size, "level_embedding_size", kMaxNetworkWidth);
  if (num_coarse_levels < 0 || num_coarse_levels > 8) {
    throw ModelError(
        fmt::format("{}: num_coarse_levels must be in [0, 8], got {}", where, num_coarse_levels));
  }
  if (!std::isfinite(body_edge_radius) || body_edge_radius <= 0.0) {
    throw ModelError(fmt::format("{}: body_edge_radius must be finite and > 0 m, got {}", where,
                                 body_edge_radius));
  }
  if (!std::isfinite(feature_thickness) || feature_thickness <= 0.0 ||
      !std::isfinite(feature_gravity)) {
    throw ModelError(fmt::format(
        "{}: feature_thickness must be finite and > 0 m and feature_gravity finite, got {} and {}",
        where, feature_thickness, feature_gravity));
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
         {"jacobi_step_feature", jacobi_step_feature},
         {"feature_thickness", feature_thickness},
         {"feature_gravity", feature_gravity},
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
    c.latent_size = read_int(j, "latent_size");
    c.mlp_hidden_layers = read_int(j, "mlp_hidden_layers");
    c.num_coarse_levels = read_int(j, "num_coarse_levels");
    c.schedule = j.at("schedule").get<std::string>();
    c.node_type_embedding_size = read_int(j, "node_type_embedding_size");
    c.level_embedding_size = read_int(j, "level_embedding_size");
    c.body_edge_radius = j.at("body_edge_radius").get<double>();
    if (j.contains("jacobi_step_feature")) {
      c.jacobi_step_feature = j.at("jacobi_step_feature").get<bool>();
      c.feature_thickness = j.at("feature_thickness").get<double>();
      c.feature_gravity = j.at("feature_gravity").get<double>();
    }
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
  } catch (const ModelError& e) {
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
