// Bounding-volume hierarchy over the triangles of a (body) mesh, for nearest-face queries.
#pragma once

#include <limits>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// The nearest point of a mesh to a query point.
struct NearestFace {
  int face = -1;          ///< triangle index, -1 when the mesh is empty or nothing lies in range
  Vec3 point;             ///< closest point on that triangle (m)
  Vec3 barycentric;       ///< weights of the triangle's three vertices giving `point`
  double distance = 0;    ///< |query - point| (m)
};

/// AABB tree over triangles, built once for a topology and refitted when vertices move
/// (O(F) refit, O(log F) expected query). Positions are kept by reference-free copy.
class TriangleBVH {
 public:
  TriangleBVH() = default;
  /// Builds the tree for `vertices` (N x 3, m) and `faces`. Throws Error on out-of-range indices.
  TriangleBVH(const Points& vertices, const Triangles& faces);

  /// Updates the vertex positions (same count, same topology) and refits the boxes; no allocation.
  void refit(const Points& vertices);

  /// Nearest triangle to `query`, searching only within `max_distance` (m); face = -1 when none.
  NearestFace nearest(const Vec3& query,
                      double max_distance = std::numeric_limits<double>::infinity()) const;

  int num_faces() const { return static_cast<int>(faces_.rows()); }
  const Points& vertices() const { return vertices_; }
  const Triangles& faces() const { return faces_; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, -1 for a leaf
    int first = 0, count = 0;   // leaf: range in order_
  };
  void refit_node(int node);
  Points vertices_;
  Triangles faces_;
  std::vector<Node> nodes_;
  std::vector<int> order_;  // face indices in leaf order
};

/// Unit normal of triangle `face` of (vertices, faces), counter-clockwise = outward.
Vec3 face_normal(const Points& vertices, const Triangles& faces, int face);

/// Uniform hash grid over points for fixed-radius nearest-neighbour queries (body edges).
class PointGrid {
 public:
  PointGrid() = default;
  /// Indexes `points` (N x 3, m) with cells of size `cell_size` (m, > 0; use the query radius).
  PointGrid(const Points& points, double cell_size);
  /// Re-indexes moved points (same count); reuses its buffers.
  void update(const Points& points);
  /// Index of the nearest point within `radius` (m) of `query`, or -1; `distance` set when found.
  int nearest(const Vec3& query, double radius, double* distance = nullptr) const;

 private:
  double cell_size_ = 1.0;
  Points points_;
  std::vector<int> cell_start_;  // CSR over hashed cells
  std::vector<int> cell_points_;
  std::vector<std::uint64_t> point_cell_;
  std::size_t table_size_ = 0;
  std::uint64_t hash_cell(long ix, long iy, long iz) const;
  void rebuild();
};

}  // namespace hood_cloth
