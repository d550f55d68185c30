#include "hood_cloth/physics/material.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {
namespace {

void require_positive(double value, const char* field, const std::string& where) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw PhysicsError(fmt::format("{}: {} must be finite and > 0, got {}", where, field, value));
  }
}

void require_non_negative(double value, const char* field, const std::string& where) {
  if (!std::isfinite(value) || value < 0.0) {
    throw PhysicsError(fmt::format("{}: {} must be finite and >= 0, got {}", where, field, value));
  }
}

}  // namespace

void Material::validate(const std::string& where) const {
  require_positive(area_density, "material area_density (kg/m^2)", where);
  require_positive(mu, "material mu (Pa)", where);
  require_positive(lambda, "material lambda (Pa)", where);
  require_positive(bending, "material bending (N*m)", where);
}

void PhysicsParams::validate(const std::string& where) const {
  require_positive(thickness, "thickness (m)", where);
  require_non_negative(gravity, "gravity (m/s^2)", where);
  require_non_negative(collision_eps, "collision_eps (m)", where);
  require_non_negative(collision_weight, "collision_weight (J/m^3)", where);
  require_non_negative(friction_mu, "friction_mu", where);
  require_non_negative(friction_radius, "friction_radius (m)", where);
  require_positive(friction_smoothing, "friction_smoothing (m)", where);
  require_non_negative(contact_search_radius, "contact_search_radius (m)", where);
  if (contact_search_radius < std::max(collision_eps, friction_radius)) {
    throw PhysicsError(fmt::format(
        "{}: contact_search_radius ({} m) must be >= collision_eps ({} m) and friction_radius "
        "({} m), else contacts inside those ranges are never found",
        where, contact_search_radius, collision_eps, friction_radius));
  }
}

}  // namespace hood_cloth
