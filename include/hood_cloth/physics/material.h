// Cloth materials and the physical constants of the incremental potential (method doc, sec. 4).
#pragma once

#include <string>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for physics inputs that cannot be used (materials, parameters, step inputs, rest
/// meshes); what() names the input and the reason.
class PhysicsError : public Error {
 public:
  using Error::Error;
};

/// Material of one garment. Units: area density kg/m^2, Lame parameters mu and lambda Pa,
/// bending stiffness k_bend N*m (as in HOOD). Defaults are HOOD's.
struct Material {
  double area_density = 0.20022;
  double mu = 23600.0;
  double lambda = 44400.0;
  double bending = 3.9626e-5;
  /// Throws PhysicsError naming `where` when a value is non-finite or not > 0.
  void validate(const std::string& where) const;
};

/// HOOD's training ranges (method doc, sec. 4): what the network has seen.
struct MaterialRange {
  double area_density_min = 0.0434, area_density_max = 0.7;  // uniform
  double mu_min = 15909.0, mu_max = 63636.0;                 // log-uniform
  double lambda_min = 3535.0, lambda_max = 93334.0;          // uniform
  double bending_min = 6.37e-8, bending_max = 1.31e-3;       // log-uniform
};

/// Constants of the incremental potential, shared by the Newton reference and the trainer's loss.
struct PhysicsParams {
  double thickness = 4.7e-4;      ///< m, multiplies the StVK energy density
  double gravity = 9.81;          ///< m/s^2 along -z (REP-103, z-up)
  double collision_eps = 2e-3;    ///< m, the penalty acts for signed distance below this
  double collision_weight = 5e5;  ///< J/m^3 (trainer ramps 5e3 -> 5e5)
  double friction_mu = 0.5;       ///< kinetic friction coefficient
  /// m, vertices whose signed distance to their contact face at t is at most this get friction
  /// (penetrating vertices included).
  double friction_radius = 2e-3;
  /// m, HOOD's |s_T| is replaced by sqrt(|s_T|^2 + d^2) - d: smooth at zero slip, so Newton
  /// sees a finite stiffness there; within d of 0 the friction force ramps up linearly.
  double friction_smoothing = 1e-4;
  double contact_search_radius = 0.05;  ///< m, beyond this no collision/friction term is built
  /// Throws PhysicsError naming `where` when a value is non-finite or out of range (negative;
  /// thickness or friction_smoothing not > 0; contact_search_radius below collision_eps or
  /// friction_radius, which would cut those terms off).
  void validate(const std::string& where) const;
};

}  // namespace hood_cloth
