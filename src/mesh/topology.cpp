#include "hood_cloth/mesh/topology.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "half_edges.h"
#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth {
namespace detail {

std::vector<HalfEdge> sorted_half_edges(const Triangles& faces) {
  std::vector<HalfEdge> sides;
  sides.reserve(static_cast<size_t>(faces.rows()) * 3);
  for (int f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k);
      const int b = faces(f, (k + 1) % 3);
      sides.push_back({std::min(a, b), std::max(a, b), f, k});
    }
  }
  std::sort(sides.begin(), sides.end(), [](const HalfEdge& p, const HalfEdge& q) {
    return std::tie(p.lo, p.hi, p.face) < std::tie(q.lo, q.hi, q.face);
  });
  return sides;
}

}  // namespace detail

MeshTopology build_topology(const TriMesh& mesh) {
  const int n = mesh.num_vertices();
  const Triangles& faces = mesh.faces;
  for (int f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (faces(f, k) < 0 || faces(f, k) >= n) {
        throw MeshError(
            fmt::format("build_topology: triangle {} references vertex {}, out of "
                        "range [0, {})",
                        f, faces(f, k), n));
      }
    }
  }

  MeshTopology topo;
  const std::vector<detail::HalfEdge> sides = detail::sorted_half_edges(faces);
  for (size_t i = 0; i < sides.size();) {
    size_t j = i + 1;
    while (j < sides.size() && sides[j].lo == sides[i].lo && sides[j].hi == sides[i].hi) ++j;
    if (j - i > 2) {
      throw MeshError(
          fmt::format("build_topology: edge ({}, {}) has {} triangles (non-manifold); "
                      "run validate_mesh first",
                      sides[i].lo, sides[i].hi, j - i));
    }
    MeshEdge e;
    e.v0 = sides[i].lo;
    e.v1 = sides[i].hi;
    e.face0 = sides[i].face;
    e.opposite0 = detail::opposite_vertex(faces, sides[i]);
    if (j - i == 2) {
      e.face1 = sides[i + 1].face;
      e.opposite1 = detail::opposite_vertex(faces, sides[i + 1]);
      topo.interior_edges.push_back(static_cast<int>(topo.edges.size()));
    }
    topo.edges.push_back(e);
    i = j;
  }

  // CSR adjacency by counting sort over the edge list.
  topo.adjacency_offsets.assign(n + 1, 0);
  for (const MeshEdge& e : topo.edges) {
    ++topo.adjacency_offsets[e.v0 + 1];
    ++topo.adjacency_offsets[e.v1 + 1];
  }
  for (int v = 0; v < n; ++v) topo.adjacency_offsets[v + 1] += topo.adjacency_offsets[v];
  topo.adjacency.resize(topo.adjacency_offsets[n]);
  std::vector<int> fill(topo.adjacency_offsets.begin(), topo.adjacency_offsets.end() - 1);
  for (const MeshEdge& e : topo.edges) {
    topo.adjacency[fill[e.v0]++] = e.v1;
    topo.adjacency[fill[e.v1]++] = e.v0;
  }
  for (int v = 0; v < n; ++v) {
    std::sort(topo.adjacency.begin() + topo.adjacency_offsets[v],
              topo.adjacency.begin() + topo.adjacency_offsets[v + 1]);
  }

  // Components by breadth-first search from the lowest unvisited vertex.
  topo.vertex_component.assign(n, -1);
  std::vector<int> queue;
  queue.reserve(n);
  for (int seed = 0; seed < n; ++seed) {
    if (topo.vertex_component[seed] >= 0) continue;
    const int id = topo.num_components++;
    topo.vertex_component[seed] = id;
    queue.assign(1, seed);
    for (size_t head = 0; head < queue.size(); ++head) {
      const int v = queue[head];
      for (int a = topo.adjacency_offsets[v]; a < topo.adjacency_offsets[v + 1]; ++a) {
        const int w = topo.adjacency[a];
        if (topo.vertex_component[w] < 0) {
          topo.vertex_component[w] = id;
          queue.push_back(w);
        }
      }
    }
  }
  return topo;
}

void triangle_areas(const Points& x, const Triangles& faces, Eigen::VectorXd& areas) {
  areas.resize(faces.rows());
  for (int f = 0; f < faces.rows(); ++f) {
    const Vec3 a = x.row(faces(f, 0)).transpose();
    const Vec3 b = x.row(faces(f, 1)).transpose();
    const Vec3 c = x.row(faces(f, 2)).transpose();
    areas[f] = 0.5 * (b - a).cross(c - a).norm();
  }
}

Eigen::VectorXd triangle_areas(const Points& x, const Triangles& faces) {
  Eigen::VectorXd areas;
  triangle_areas(x, faces, areas);
  return areas;
}

void vertex_normals(const Points& x, const Triangles& faces, Points& normals) {
  normals.resize(x.rows(), 3);
  normals.setZero();
  for (int f = 0; f < faces.rows(); ++f) {
    const Vec3 a = x.row(faces(f, 0)).transpose();
    const Vec3 b = x.row(faces(f, 1)).transpose();
    const Vec3 c = x.row(faces(f, 2)).transpose();
    // The cross product is twice the area times the unit normal: summing it area-weights.
    const Vec3 weighted = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) normals.row(faces(f, k)) += weighted.transpose();
  }
  for (int v = 0; v < normals.rows(); ++v) {
    const double len = normals.row(v).norm();
    if (len > 0.0) normals.row(v) /= len;
  }
}

Points vertex_normals(const Points& x, const Triangles& faces) {
  Points normals;
  vertex_normals(x, faces, normals);
  return normals;
}

Eigen::VectorXd lumped_masses(const Points& rest, const Triangles& faces, double area_density) {
  if (!std::isfinite(area_density) || area_density <= 0.0) {
    throw MeshError(fmt::format("lumped_masses: area_density must be finite and > 0 kg/m^2, got {}",
                                area_density));
  }
  const Eigen::VectorXd areas = triangle_areas(rest, faces);
  Eigen::VectorXd masses = Eigen::VectorXd::Zero(rest.rows());
  for (int f = 0; f < faces.rows(); ++f) {
    const double share = areas[f] * area_density / 3.0;
    for (int k = 0; k < 3; ++k) masses[faces(f, k)] += share;
  }
  return masses;
}

}  // namespace hood_cloth
