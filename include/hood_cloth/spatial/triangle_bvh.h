// Spatial queries on meshes and point sets: a bounding-volume hierarchy over triangles for
// nearest-face queries (collision energy, friction) and a uniform hash grid over points for
// fixed-radius nearest-neighbour queries (the network's body edges). Units are metres.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// The nearest point of a mesh to a query point.
struct NearestFace {
  int face = -1;  ///< triangle index, -1 when the mesh is empty or nothing lies in range
  Vec3 point = Vec3::Zero();        ///< closest point on that triangle (m)
  Vec3 barycentric = Vec3::Zero();  ///< weights of the triangle's three vertices giving `point`
  double distance = 0;              ///< |query - point| (m)
};

/// Closest point to `p` on the triangle (a, b, c), exact (Ericson, Real-Time Collision Detection,
/// 5.1.5), with its barycentric weights (w_a, w_b, w_c), each in [0, 1], summing to 1.
/// Degenerate (zero-area) triangles are handled as the union of their edges.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                               Vec3* barycentric);

/// AABB tree over triangles, built once for a topology and refitted when vertices move
/// (O(F) refit, O(log F) expected query). The tree keeps its own copy of the positions.
/// Queries are const and may run concurrently from several threads.
class TriangleBVH {
 public:
  TriangleBVH() = default;
  /// Builds the tree for `vertices` (N x 3, m) and `faces` (F x 3 indices into `vertices`):
  /// median split on the longest axis of the centroid bounds, leaves of at most 4 triangles.
  /// Throws Error on out-of-range indices or non-finite positions.
  TriangleBVH(const Points& vertices, const Triangles& faces);

  /// Updates the vertex positions (same count, same topology) and refits the boxes bottom-up in
  /// O(F); no allocation. Throws Error when the vertex count differs from the build's.
  void refit(const Points& vertices);

  /// Nearest triangle to `query` (m), searching only within `max_distance` (m, inclusive);
  /// face = -1 when the mesh is empty or no triangle lies that close. Branch-and-bound descent,
  /// nearer child first. Throws Error when `query` is not finite or `max_distance` is negative
  /// or NaN.
  NearestFace nearest(const Vec3& query,
                      double max_distance = std::numeric_limits<double>::infinity()) const;

  /// nearest() for every row of `queries` (Q x 3, m); `out` is resized to Q (no allocation once
  /// it has that size). Throws as nearest() does.
  void nearest_all(const Points& queries, double max_distance, std::vector<NearestFace>* out) const;

  /// Unit normal of triangle `face` at the current positions (see face_normal()).
  Vec3 face_normal(int face) const;

  /// Number of triangles indexed.
  int num_faces() const { return static_cast<int>(faces_.rows()); }
  /// The positions of the last build or refit (N x 3, m) and the triangles.
  const Points& vertices() const { return vertices_; }
  const Triangles& faces() const { return faces_; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, -1 for a leaf; children always follow their parent
    int first = 0, count = 0;   // leaf: range in order_
  };
  int build_node(std::vector<Vec3>& centroids, int first, int count);
  void test_leaf(const Node& node, const Vec3& query, NearestFace* best, double* best_d2) const;
  Points vertices_;
  Triangles faces_;
  std::vector<Node> nodes_;  // pre-order: nodes_[0] is the root
  std::vector<int> order_;   // face indices in leaf order
};

/// Unit normal of triangle `face` of (vertices, faces), counter-clockwise = outward; zero for a
/// degenerate triangle. Throws Error when `face` is out of range.
Vec3 face_normal(const Points& vertices, const Triangles& faces, int face);

/// Signed distance (m) from `p` to the plane of triangle `face`, positive on the side its
/// normal points to (outside for a counter-clockwise closed mesh); 0 for a degenerate triangle.
/// Throws Error when `face` is out of range.
double signed_plane_distance(const Points& vertices, const Triangles& faces, int face,
                             const Vec3& p);

/// Uniform hash grid over points for fixed-radius nearest-neighbour queries (body edges).
/// Queries are const and may run concurrently from several threads.
class PointGrid {
 public:
  PointGrid() = default;
  /// Indexes `points` (N x 3, m) with cells of size `cell_size` (m, > 0; use the query radius).
  /// Throws Error when `cell_size` is not positive and finite or a point is not finite.
  PointGrid(const Points& points, double cell_size);
  /// Re-indexes moved points (same count); reuses its buffers (no allocation). Throws Error when
  /// the count differs or a point is not finite.
  void update(const Points& points);
  /// Index of the nearest point within `radius` (m, inclusive) of `query` (m), or -1; ties go to
  /// the lower index. `distance` (m) is set when found. Throws Error when `query` is not finite
  /// or `radius` is negative or NaN.
  int nearest(const Vec3& query, double radius, double* distance = nullptr) const;

  /// Number of points indexed.
  int num_points() const { return static_cast<int>(points_.rows()); }
  /// Cell edge length (m).
  double cell_size() const { return cell_size_; }
  /// The points of the last build or update (N x 3, m).
  const Points& points() const { return points_; }

 private:
  double cell_size_ = 1.0;
  Points points_;
  std::vector<int> cell_start_;            // CSR over hashed buckets: bucket b holds
  std::vector<int> cell_points_;           // cell_points_[cell_start_[b] .. cell_start_[b + 1])
  std::vector<std::uint64_t> point_cell_;  // bucket of each point
  std::size_t table_size_ = 0;             // number of buckets, a power of two
  std::uint64_t hash_cell(long ix, long iy, long iz) const;
  long cell_coord(double x) const;
  int nearest_brute(const Vec3& query, double radius2, double* best_d2) const;
  void rebuild();
};

}  // namespace hood_cloth
