// Internal to hood_cloth_mesh: the triangle corners grouped by undirected edge, shared by
// validate_mesh() (which must see non-manifold edges) and build_topology().
#pragma once

#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {
namespace detail {

/// Side `corner` of triangle `face`: from faces(face, corner) to faces(face, (corner + 1) % 3);
/// lo < hi are its vertices, whatever its direction.
struct HalfEdge {
  int lo, hi, face, corner;
};

/// The three sides of every triangle, sorted by (lo, hi, face): the sides of one undirected edge
/// are consecutive, in face order. Indices are not checked.
std::vector<HalfEdge> sorted_half_edges(const Triangles& faces);

/// True when side `h` runs from lo to hi (and false when from hi to lo).
inline bool runs_forward(const Triangles& faces, const HalfEdge& h) {
  return faces(h.face, h.corner) == h.lo;
}

/// The vertex of h.face opposite side `h`.
inline int opposite_vertex(const Triangles& faces, const HalfEdge& h) {
  return faces(h.face, (h.corner + 2) % 3);
}

}  // namespace detail
}  // namespace hood_cloth
