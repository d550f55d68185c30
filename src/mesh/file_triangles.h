// Internal to hood_cloth_mesh: what the project's own file readers (read_ply(), read_obj())
// return, and the polygon splitting and vertex culling they share.
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {
namespace detail {

/// The triangles of a mesh file: file units, indices into `vertices`.
struct FileTriangles {
  std::vector<Vec3> vertices;                 ///< the vertices a triangle uses, in file order
  std::vector<std::array<int, 3>> triangles;  ///< every face, polygons split (see triangulate())
};

/// Appends the triangles of the polygon `corners` (indices into `vertices`, each in range) to
/// `triangles`. A quad is split along the diagonal that keeps both triangles on the same side (a
/// concave quad too); larger polygons are split as a fan from their first corner (convex
/// polygons). Fewer than three corners give nothing.
void triangulate(const std::vector<int>& corners, const std::vector<Vec3>& vertices,
                 std::vector<std::array<int, 3>>& triangles);

/// Drops the vertices of `mesh` that no triangle uses, keeping the others in their order, and
/// re-indexes the triangles (as assimp's readers return only the vertices of faces).
void keep_used_vertices(FileTriangles& mesh);

/// Whether `a` and `b` are equal ignoring ASCII case.
bool iequals(std::string_view a, std::string_view b);

}  // namespace detail
}  // namespace hood_cloth
