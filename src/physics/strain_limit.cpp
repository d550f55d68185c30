#include "hood_cloth/physics/strain_limit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {

StrainLimitReport limit_edge_stretch(const ClothModel& cloth, double max_stretch,
                                     int max_iterations, Points& x) {
  if (x.rows() != cloth.num_vertices() || x.cols() != 3) {
    throw Error(fmt::format("limit_edge_stretch: positions are {} x {}, the cloth has {} vertices",
                            x.rows(), x.cols(), cloth.num_vertices()));
  }
  if (!(max_stretch > 0) || !std::isfinite(max_stretch) || max_iterations < 1) {
    throw Error(fmt::format(
        "limit_edge_stretch: max_stretch must be > 0 and finite (got {}), max_iterations >= 1 "
        "(got {})",
        max_stretch, max_iterations));
  }
  StrainLimitReport report;
  const double bound = 1.0 + max_stretch;
  for (const auto& e : cloth.topology.edges) {
    const double rest = (cloth.rest.row(e.v1) - cloth.rest.row(e.v0)).norm();
    const double stretch = (x.row(e.v1) - x.row(e.v0)).norm() / rest - 1.0;
    if (stretch > max_stretch) {
      ++report.corrected_edges;
      report.max_stretch_before = std::max(report.max_stretch_before, stretch);
    }
  }
  if (report.corrected_edges == 0) return report;
  // Each edge over the bound is shortened to it; a sweep that finds none over the bound by more
  // than kTolerance of its rest length ends the loop.
  constexpr double kTolerance = 1e-4;
  constexpr double kOverRelaxation = 1.5;
  for (int sweep = 0; sweep < max_iterations; ++sweep) {
    ++report.iterations;
    bool over = false;
    for (const auto& e : cloth.topology.edges) {
      const double w0 = cloth.is_pinned(e.v0) ? 0.0 : 1.0 / cloth.mass(e.v0);
      const double w1 = cloth.is_pinned(e.v1) ? 0.0 : 1.0 / cloth.mass(e.v1);
      if (!(w0 + w1 > 0)) continue;
      const Vec3 d = (x.row(e.v1) - x.row(e.v0)).transpose();
      const double length = d.norm();
      const double rest = (cloth.rest.row(e.v1) - cloth.rest.row(e.v0)).norm();
      const double limit = bound * rest;
      if (!(length > limit)) continue;  // NaN lengths are left to the caller's finite check
      over = over || length > limit + kTolerance * rest;
      // Over-relaxed: the edge ends kOverRelaxation - 1 of its excess below the bound, which
      // a stretch bound allows, and the sweeps converge several times faster.
      const Vec3 correction = kOverRelaxation * (length - limit) / (length * (w0 + w1)) * d;
      x.row(e.v0) += (w0 * correction).transpose();
      x.row(e.v1) -= (w1 * correction).transpose();
    }
    if (!over) break;
  }
  return report;
}

}  // namespace hood_cloth
