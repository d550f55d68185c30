#include "hood_cloth/physics/segment_search.h"

#include <fmt/format.h>

#include <cmath>

namespace hood_cloth {

void SegmentSearchOptions::validate() const {
  if (!(alpha_max >= 1.0) || !std::isfinite(alpha_max)) {
    throw PhysicsError(
        fmt::format("segment search: alpha_max ({}) must be finite and >= 1", alpha_max));
  }
  if (max_halvings < 0 || max_halvings > 30) {
    throw PhysicsError(
        fmt::format("segment search: max_halvings ({}) must be in [0, 30]", max_halvings));
  }
}

SegmentSearch::SegmentSearch(SegmentSearchOptions options) : options_(options) {
  options_.validate();
}

SegmentSearchReport SegmentSearch::run(const IncrementalPotential& potential, const Points& from,
                                       Points* x) {
  if (!from.allFinite()) throw PhysicsError("segment search: the start is not finite");
  const double start_energy = potential.gradient(from, gradient_);
  return run(potential, from, start_energy, gradient_, x);
}

SegmentSearchReport SegmentSearch::run(const IncrementalPotential& potential, const Points& from,
                                       double start_energy, const Eigen::VectorXd& gradient,
                                       Points* x) {
  if (x->rows() != from.rows()) {
    throw PhysicsError(fmt::format("segment search: the proposal has {} rows, the start {}",
                                   x->rows(), from.rows()));
  }
  if (gradient.size() != 3 * from.rows()) {
    throw PhysicsError(fmt::format("segment search: the gradient has {} entries for {} vertices",
                                   gradient.size(), from.rows()));
  }
  if (!from.allFinite()) throw PhysicsError("segment search: the start is not finite");
  SegmentSearchReport report;
  report.start_energy = start_energy;
  report.value_evaluations = 1;
  if (!x->allFinite()) {
    report.alpha = 0.0;
    report.proposal_energy = report.energy = report.start_energy;
    *x = from;
    return report;
  }
  report.proposal_energy = potential.value(*x);
  ++report.value_evaluations;
  direction_ = *x - from;
  // phi'(0) = g . d (the gradient is vertex-major, as Points' rows).
  const double slope =
      gradient.dot(Eigen::Map<const Eigen::VectorXd>(direction_.data(), direction_.size()));
  double best_alpha = 1.0, best = report.proposal_energy;
  if (!(best <= report.start_energy)) {
    best_alpha = 0.0;
    best = report.start_energy;
  }
  const auto try_alpha = [&](double alpha) {
    trial_ = from + alpha * direction_;
    const double e = potential.value(trial_);
    ++report.value_evaluations;
    if (e < best) {
      best = e;
      best_alpha = alpha;
    }
  };
  if (slope < 0.0) {
    // The quadratic with phi(0), phi'(0) and phi(1); without curvature, alpha_max.
    const double curvature = report.proposal_energy - report.start_energy - slope;
    double alpha = curvature > 0.0 ? std::min(-slope / (2.0 * curvature), options_.alpha_max)
                                   : options_.alpha_max;
    if (std::abs(alpha - 1.0) > 1e-3) try_alpha(alpha);
    for (int k = 0; k < options_.max_halvings && best_alpha == 0.0; ++k) {
      alpha = 0.5 * std::min(alpha, 1.0);
      try_alpha(alpha);
    }
  }
  report.alpha = best_alpha;
  report.energy = best;
  if (best_alpha == 0.0) {
    *x = from;
  } else if (best_alpha != 1.0) {
    *x = from + best_alpha * direction_;
  }
  return report;
}

}  // namespace hood_cloth
