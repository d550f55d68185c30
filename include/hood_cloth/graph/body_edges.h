// HOOD's body edges: each garment vertex linked to its nearest body vertex when that lies within
// a radius (3 cm in HOOD; docs/hood-method.md section 1). Recomputed every step.
#pragma once

#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {

/// HOOD's body-edge radius (m).
constexpr double kBodyEdgeRadius = 0.03;

/// Garment-body pairs, one per garment vertex that has a body vertex within the radius, in
/// ascending garment order. The network uses each pair in both directions (garment -> body and
/// body -> garment); the reverse direction's features are the negated vectors.
struct BodyEdges {
  std::vector<int> garment;  ///< garment vertex index, ascending
  std::vector<int> body;     ///< index of its nearest body vertex (into the grid's points)

  /// Number of pairs.
  int size() const { return static_cast<int>(garment.size()); }
};

/// For every garment vertex (rows of `garment`, N x 3, m, same frame as the body), the nearest
/// point of `body_grid` within `radius` (m, inclusive; ties to the lower body index), into
/// `edges` (cleared; no allocation once its capacity suffices). Build the grid over the body
/// vertices at the same time step with a cell size near `radius`. Throws Error (from PointGrid)
/// on a non-finite garment position or a negative radius.
void find_body_edges(const Points& garment, const PointGrid& body_grid, double radius,
                     BodyEdges* edges);

/// As above, returning a new BodyEdges, with HOOD's radius by default.
BodyEdges find_body_edges(const Points& garment, const PointGrid& body_grid,
                          double radius = kBodyEdgeRadius);

}  // namespace hood_cloth
