#include "hood_cloth/physics/jacobi_pcg.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {
namespace {

SegmentSearchOptions search_options(const JacobiPcgOptions& options) {
  options.validate();
  SegmentSearchOptions o;
  o.alpha_max = options.alpha_max;
  return o;
}

}  // namespace

void JacobiPcgOptions::validate() const {
  if (iterations < 1 || iterations > 100) {
    throw PhysicsError(fmt::format("Jacobi PCG: iterations ({}) must be in [1, 100]", iterations));
  }
  if (!(alpha_max >= 1.0) || !std::isfinite(alpha_max)) {
    throw PhysicsError(
        fmt::format("Jacobi PCG: alpha_max ({}) must be finite and >= 1", alpha_max));
  }
}

JacobiPcg::JacobiPcg(JacobiPcgOptions options)
    : options_(options), search_(search_options(options)) {}

void JacobiPcg::search_along(const IncrementalPotential& potential, double* energy, Points* x,
                             JacobiPcgReport* report) {
  start_ = *x;
  *x += direction_;
  const SegmentSearchReport s = search_.run(potential, start_, *energy, gradient_, x);
  report->value_evaluations += s.value_evaluations - 1;  // E(start) was given
  if (s.alpha == 0.0) return;                            // *x is the start: g holds
  *energy = s.energy;
  potential.gradient(*x, gradient_);
  ++report->gradient_evaluations;
}

JacobiPcgReport JacobiPcg::run(const IncrementalPotential& potential,
                               const Eigen::VectorXd& coefficients, Points* x) {
  const ClothModel& cloth = potential.cloth();
  const int n = cloth.num_vertices();
  if (x->rows() != n || coefficients.size() != n) {
    throw PhysicsError(fmt::format(
        "Jacobi PCG: {} positions and {} stiffness coefficients for a garment of {} vertices",
        x->rows(), coefficients.size(), n));
  }
  JacobiPcgReport report;
  if (!x->allFinite()) return report;
  const double dt = potential.inputs().dt;
  const Material& material = cloth.material;
  diagonal_ = cloth.mass / (dt * dt) +
              potential.params().thickness * (2.0 * material.mu + material.lambda) * coefficients;
  free_.assign(static_cast<size_t>(n), 1);
  for (int v : cloth.pinned) free_[static_cast<size_t>(v)] = 0;
  double free_mass = 0.0;
  for (int v = 0; v < n; ++v) {
    if (free_[static_cast<size_t>(v)]) free_mass += cloth.mass[v];
  }
  direction_.setZero(n, 3);
  previous_direction_.setZero(n, 3);
  preconditioned_.setZero(3 * n);

  double energy = potential.gradient(*x, gradient_);
  report.start_energy = energy;
  report.gradient_evaluations = 1;
  double previous_gz = 0.0;  // g . z of the previous iteration, for beta
  for (int k = 0; k < options_.iterations; ++k) {
    const double before = energy;
    const bool restart = k == 0 || !options_.conjugate;
    if (options_.translation && free_mass > 0.0) {
      Vec3 total = Vec3::Zero();
      for (int v = 0; v < n; ++v) {
        if (free_[static_cast<size_t>(v)]) total += gradient_.segment<3>(3 * v);
      }
      const Eigen::RowVector3d t = (-total * (dt * dt) / free_mass).transpose();
      for (int v = 0; v < n; ++v) {
        if (free_[static_cast<size_t>(v)]) direction_.row(v) = t;
      }
      search_along(potential, &energy, x, &report);
    }
    double gz = 0.0, g_dz = 0.0;
    for (int v = 0; v < n; ++v) {
      if (!free_[static_cast<size_t>(v)]) continue;
      const Vec3 g = gradient_.segment<3>(3 * v);
      const Vec3 z = g / diagonal_[v];
      gz += g.dot(z);
      g_dz += g.dot(z - preconditioned_.segment<3>(3 * v));
      preconditioned_.segment<3>(3 * v) = z;
    }
    const double beta = !restart && previous_gz > 0.0 ? std::max(0.0, g_dz / previous_gz) : 0.0;
    previous_gz = gz;
    for (int v = 0; v < n; ++v) {
      if (!free_[static_cast<size_t>(v)]) continue;
      direction_.row(v) = -preconditioned_.segment<3>(3 * v).transpose();
      if (beta > 0.0) direction_.row(v) += beta * previous_direction_.row(v);
    }
    previous_direction_ = direction_;
    search_along(potential, &energy, x, &report);
    ++report.iterations;
    if (!(before - energy > 1e-12 * std::abs(before))) break;
  }
  report.energy = energy;
  return report;
}

}  // namespace hood_cloth
