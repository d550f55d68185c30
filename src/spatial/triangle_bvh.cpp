#include "hood_cloth/spatial/triangle_bvh.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace hood_cloth {
namespace {

constexpr int kLeafSize = 4;
// Median splits give a depth of at most log2(F / kLeafSize) + 1 < 32 for any int face count, and
// a depth-first traversal never holds more than depth + 1 pending nodes.
constexpr int kMaxStack = 64;

Vec3 vertex(const Points& v, int i) { return v.row(i).transpose(); }

// Closest point on segment [a, b] to p; t in [0, 1] is the weight of b.
Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, double* t) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  *t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return a + *t * ab;
}

void check_face_index(const Triangles& faces, int face, const char* what) {
  if (face < 0 || face >= faces.rows()) {
    throw Error(fmt::format("{}: face {} out of range [0, {})", what, face, faces.rows()));
  }
}

}  // namespace

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                               Vec3* barycentric) {
  const Vec3 ab = b - a, ac = c - a;
  // Ericson's region tests assume a non-degenerate triangle; for a sliver below this relative
  // area the nearest point on its edges is within rounding of the exact answer.
  const double cross2 = ab.cross(ac).squaredNorm();
  const double scale2 = std::max({ab.squaredNorm(), ac.squaredNorm(), (c - b).squaredNorm()});
  if (!(cross2 > 1e-24 * scale2 * scale2)) {
    double t_ab, t_bc, t_ca;
    const Vec3 q_ab = closest_on_segment(p, a, b, &t_ab);
    const Vec3 q_bc = closest_on_segment(p, b, c, &t_bc);
    const Vec3 q_ca = closest_on_segment(p, c, a, &t_ca);
    const double d_ab = (p - q_ab).squaredNorm(), d_bc = (p - q_bc).squaredNorm(),
                 d_ca = (p - q_ca).squaredNorm();
    if (d_ab <= d_bc && d_ab <= d_ca) {
      *barycentric = Vec3(1 - t_ab, t_ab, 0);
      return q_ab;
    }
    if (d_bc <= d_ca) {
      *barycentric = Vec3(0, 1 - t_bc, t_bc);
      return q_bc;
    }
    *barycentric = Vec3(t_ca, 0, 1 - t_ca);
    return q_ca;
  }
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    *barycentric = Vec3(1, 0, 0);
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    *barycentric = Vec3(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    *barycentric = Vec3(1 - v, v, 0);
    return a + v * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    *barycentric = Vec3(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    *barycentric = Vec3(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    *barycentric = Vec3(0, 1 - w, w);
    return b + w * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  *barycentric = Vec3(1 - v - w, v, w);
  return a + v * ab + w * ac;
}

TriangleBVH::TriangleBVH(const Points& vertices, const Triangles& faces)
    : vertices_(vertices), faces_(faces) {
  if (!vertices_.allFinite()) throw Error("TriangleBVH: vertex positions are not finite");
  const int n = static_cast<int>(vertices_.rows());
  for (int f = 0; f < faces_.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces_(f, k) < 0 || faces_(f, k) >= n) {
        throw Error(fmt::format("TriangleBVH: face {} references vertex {}, mesh has {} vertices",
                                f, faces_(f, k), n));
      }
    }
  }
  const int num = num_faces();
  if (num == 0) return;
  std::vector<Vec3> centroids(num);
  order_.resize(num);
  for (int f = 0; f < num; ++f) {
    order_[f] = f;
    centroids[f] = (vertex(vertices_, faces_(f, 0)) + vertex(vertices_, faces_(f, 1)) +
                    vertex(vertices_, faces_(f, 2))) /
                   3.0;
  }
  nodes_.reserve(2 * ((num + kLeafSize - 1) / kLeafSize));
  build_node(centroids, 0, num);
  refit(vertices_);
}

int TriangleBVH::build_node(std::vector<Vec3>& centroids, int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  Eigen::AlignedBox3d bounds;
  for (int i = first; i < first + count; ++i) bounds.extend(centroids[order_[i]]);
  int axis;
  bounds.sizes().maxCoeff(&axis);
  // Median split by count: balanced, so the depth stays logarithmic even for coincident centroids.
  const int half = count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + first + half,
                   order_.begin() + first + count,
                   [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
  const int left = build_node(centroids, first, half);
  const int right = build_node(centroids, first + half, count - half);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

void TriangleBVH::refit(const Points& vertices) {
  if (vertices.rows() != vertices_.rows()) {
    throw Error(fmt::format("TriangleBVH::refit: got {} vertices, the tree was built for {}",
                            vertices.rows(), vertices_.rows()));
  }
  if (&vertices != &vertices_) vertices_ = vertices;  // same size: Eigen copies in place
  // Children follow their parent in nodes_, so a reverse sweep visits children first.
  for (int i = static_cast<int>(nodes_.size()) - 1; i >= 0; --i) {
    Node& node = nodes_[i];
    if (node.left < 0) {
      node.box.setEmpty();
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int f = order_[k];
        for (int j = 0; j < 3; ++j) node.box.extend(vertex(vertices_, faces_(f, j)));
      }
    } else {
      node.box = nodes_[node.left].box.merged(nodes_[node.right].box);
    }
  }
}

void TriangleBVH::test_leaf(const Node& node, const Vec3& query, NearestFace* best,
                            double* best_d2) const {
  for (int k = node.first; k < node.first + node.count; ++k) {
    const int f = order_[k];
    Vec3 bary;
    const Vec3 point = closest_point_on_triangle(query, vertex(vertices_, faces_(f, 0)),
                                                 vertex(vertices_, faces_(f, 1)),
                                                 vertex(vertices_, faces_(f, 2)), &bary);
    const double d2 = (query - point).squaredNorm();
    // Inclusive bound for the first hit (max_distance is inclusive), strict afterwards.
    if (d2 < *best_d2 || (best->face < 0 && d2 <= *best_d2)) {
      *best_d2 = d2;
      best->face = f;
      best->point = point;
      best->barycentric = bary;
    }
  }
}

NearestFace TriangleBVH::nearest(const Vec3& query, double max_distance) const {
  if (!query.allFinite()) throw Error("TriangleBVH::nearest: query point is not finite");
  if (!(max_distance >= 0)) {
    throw Error(fmt::format("TriangleBVH::nearest: max_distance {} must be >= 0", max_distance));
  }
  NearestFace best;
  if (nodes_.empty()) return best;
  double best_d2 = max_distance * max_distance;
  std::array<int, kMaxStack> stack;
  int top = 0;
  if (nodes_[0].box.squaredExteriorDistance(query) <= best_d2) stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.box.squaredExteriorDistance(query) > best_d2) continue;  // pruned since pushed
    if (node.left < 0) {
      test_leaf(node, query, &best, &best_d2);
      continue;
    }
    const double dl = nodes_[node.left].box.squaredExteriorDistance(query);
    const double dr = nodes_[node.right].box.squaredExteriorDistance(query);
    // Push the farther child first so the nearer one is searched first and tightens the bound.
    const bool left_first = dl <= dr;
    const int near_child = left_first ? node.left : node.right;
    const int far_child = left_first ? node.right : node.left;
    if ((left_first ? dr : dl) <= best_d2) stack[top++] = far_child;
    if ((left_first ? dl : dr) <= best_d2) stack[top++] = near_child;
  }
  if (best.face >= 0) best.distance = std::sqrt(best_d2);
  return best;
}

void TriangleBVH::nearest_all(const Points& queries, double max_distance,
                              std::vector<NearestFace>* out) const {
  out->resize(static_cast<std::size_t>(queries.rows()));
  for (int i = 0; i < queries.rows(); ++i) {
    (*out)[i] = nearest(queries.row(i).transpose(), max_distance);
  }
}

Vec3 TriangleBVH::face_normal(int face) const {
  return hood_cloth::face_normal(vertices_, faces_, face);
}

Vec3 face_normal(const Points& vertices, const Triangles& faces, int face) {
  check_face_index(faces, face, "face_normal");
  const Vec3 a = vertex(vertices, faces(face, 0));
  return (vertex(vertices, faces(face, 1)) - a)
      .cross(vertex(vertices, faces(face, 2)) - a)
      .normalized();  // Eigen leaves a zero vector unchanged
}

double signed_plane_distance(const Points& vertices, const Triangles& faces, int face,
                             const Vec3& p) {
  check_face_index(faces, face, "signed_plane_distance");
  return face_normal(vertices, faces, face).dot(p - vertex(vertices, faces(face, 0)));
}

}  // namespace hood_cloth
