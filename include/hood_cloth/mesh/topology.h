// Connectivity derived from a triangle mesh: edges, the two faces beside each edge, components.
#pragma once

#include <array>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// One undirected mesh edge with v0 < v1, and the faces on each side (-1 where there is none).
/// face0 < face1 where both exist.
struct MeshEdge {
  int v0 = -1, v1 = -1;
  int face0 = -1, face1 = -1;
  /// Vertex of face0 (resp. face1) opposite the edge, -1 where the face is missing.
  int opposite0 = -1, opposite1 = -1;
  bool interior() const { return face1 >= 0; }
};

/// Connectivity of a mesh, computed once. Edges are sorted by (v0, v1).
struct MeshTopology {
  std::vector<MeshEdge> edges;
  /// Indices into `edges` of the edges with two faces (the hinges of the bending energy).
  std::vector<int> interior_edges;
  /// CSR vertex adjacency: neighbours of v are adjacency[adjacency_offsets[v] ..
  /// adjacency_offsets[v+1]), sorted.
  std::vector<int> adjacency_offsets;
  std::vector<int> adjacency;
  /// Component id of each vertex (0..num_components-1), through shared edges. Components are
  /// numbered in the order of their lowest vertex; a vertex on no edge is a component of its own.
  std::vector<int> vertex_component;
  int num_components = 0;
};

/// Builds the connectivity of `mesh`. Assumes a valid mesh (see validate_mesh); throws MeshError
/// for what would break the result: an index out of range or an edge with more than two faces.
MeshTopology build_topology(const TriMesh& mesh);

/// Area of each triangle (m^2) for positions `x` (N x 3). `faces` must index into `x`.
Eigen::VectorXd triangle_areas(const Points& x, const Triangles& faces);

/// As above, into `areas` (resized to F only when its size differs: no allocation per step).
void triangle_areas(const Points& x, const Triangles& faces, Eigen::VectorXd& areas);

/// Area-weighted unit vertex normals (N x 3) for positions `x`; zero rows for isolated vertices
/// (and for vertices whose adjacent triangles all have zero area). Orientation follows the
/// right-hand rule of `faces`. `faces` must index into `x`.
Points vertex_normals(const Points& x, const Triangles& faces);

/// As above, into `normals` (resized to N x 3 only when its size differs).
void vertex_normals(const Points& x, const Triangles& faces, Points& normals);

/// Lumped vertex masses (kg): each triangle's rest area times `area_density` (kg/m^2) split
/// equally among its three vertices. `faces` must index into `rest`. Throws MeshError unless
/// area_density is finite and > 0.
Eigen::VectorXd lumped_masses(const Points& rest, const Triangles& faces, double area_density);

}  // namespace hood_cloth
