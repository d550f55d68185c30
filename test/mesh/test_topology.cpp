#include <gtest/gtest.h>

#include <cmath>

#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "mesh_test_util.h"

namespace hood_cloth {
namespace {

using test::concat;
using test::cube;
using test::grid;
using test::square;

std::vector<int> neighbours(const MeshTopology& t, int v) {
  return {t.adjacency.begin() + t.adjacency_offsets[v],
          t.adjacency.begin() + t.adjacency_offsets[v + 1]};
}

bool face_has(const TriMesh& m, int f, int v) {
  return m.faces(f, 0) == v || m.faces(f, 1) == v || m.faces(f, 2) == v;
}

/// Checks the invariants every topology must satisfy against its mesh.
void expect_consistent(const TriMesh& m, const MeshTopology& t) {
  for (size_t e = 0; e < t.edges.size(); ++e) {
    const MeshEdge& edge = t.edges[e];
    EXPECT_LT(edge.v0, edge.v1);
    if (e > 0) {
      EXPECT_TRUE(std::make_pair(t.edges[e - 1].v0, t.edges[e - 1].v1) <
                  std::make_pair(edge.v0, edge.v1));
    }
    ASSERT_GE(edge.face0, 0);
    for (const auto& [face, opposite] :
         {std::make_pair(edge.face0, edge.opposite0), std::make_pair(edge.face1, edge.opposite1)}) {
      if (face < 0) {
        EXPECT_EQ(opposite, -1);
        continue;
      }
      EXPECT_TRUE(face_has(m, face, edge.v0) && face_has(m, face, edge.v1));
      EXPECT_TRUE(face_has(m, face, opposite));
      EXPECT_NE(opposite, edge.v0);
      EXPECT_NE(opposite, edge.v1);
    }
    if (edge.interior()) {
      EXPECT_LT(edge.face0, edge.face1);
    }
  }
  size_t interior = 0;
  for (const MeshEdge& edge : t.edges) interior += edge.interior();
  EXPECT_EQ(t.interior_edges.size(), interior);
  for (const int e : t.interior_edges) EXPECT_TRUE(t.edges[e].interior());

  ASSERT_EQ(t.adjacency_offsets.size(), static_cast<size_t>(m.num_vertices() + 1));
  EXPECT_EQ(t.adjacency.size(), 2 * t.edges.size());
  for (int v = 0; v < m.num_vertices(); ++v) {
    const std::vector<int> nb = neighbours(t, v);
    EXPECT_TRUE(std::is_sorted(nb.begin(), nb.end()));
    for (const int w : nb) {
      const std::vector<int> back = neighbours(t, w);
      EXPECT_TRUE(std::binary_search(back.begin(), back.end(), v));
      EXPECT_EQ(t.vertex_component[v], t.vertex_component[w]);
    }
  }
}

TEST(Topology, TwoTriangleSquareHandChecked) {
  const TriMesh m = square();  // (0,1,2) and (0,2,3)
  const MeshTopology t = build_topology(m);
  ASSERT_EQ(t.edges.size(), 5u);
  const std::vector<std::pair<int, int>> expected = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {2, 3}};
  for (size_t e = 0; e < expected.size(); ++e) {
    EXPECT_EQ(std::make_pair(t.edges[e].v0, t.edges[e].v1), expected[e]) << "edge " << e;
  }
  ASSERT_EQ(t.interior_edges, std::vector<int>{1});
  const MeshEdge& diagonal = t.edges[1];
  EXPECT_EQ(diagonal.face0, 0);
  EXPECT_EQ(diagonal.opposite0, 1);
  EXPECT_EQ(diagonal.face1, 1);
  EXPECT_EQ(diagonal.opposite1, 3);
  // Boundary edges: the one face and its third vertex.
  EXPECT_EQ(t.edges[0].face0, 0);
  EXPECT_EQ(t.edges[0].opposite0, 2);
  EXPECT_EQ(t.edges[0].face1, -1);
  EXPECT_EQ(t.edges[0].opposite1, -1);
  EXPECT_EQ(t.edges[2].face0, 1);
  EXPECT_EQ(t.edges[2].opposite0, 2);
  EXPECT_EQ(t.edges[4].face0, 1);
  EXPECT_EQ(t.edges[4].opposite0, 0);

  EXPECT_EQ(neighbours(t, 0), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(neighbours(t, 1), (std::vector<int>{0, 2}));
  EXPECT_EQ(neighbours(t, 2), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(neighbours(t, 3), (std::vector<int>{0, 2}));
  EXPECT_EQ(t.num_components, 1);
  EXPECT_EQ(t.vertex_component, (std::vector<int>{0, 0, 0, 0}));
  expect_consistent(m, t);
}

TEST(Topology, GridEdgeCountsAndHinges) {
  const int nx = 3, ny = 2;
  const TriMesh m = grid(nx, ny);
  const MeshTopology t = build_topology(m);
  // Horizontal + vertical + diagonal edges; the boundary has 2 (nx + ny) of them.
  const int edges = nx * (ny + 1) + ny * (nx + 1) + nx * ny;
  EXPECT_EQ(static_cast<int>(t.edges.size()), edges);
  EXPECT_EQ(static_cast<int>(t.interior_edges.size()), edges - 2 * (nx + ny));
  EXPECT_EQ(m.num_vertices() - edges + m.num_faces(), 1);  // Euler characteristic of a disc
  EXPECT_EQ(t.num_components, 1);
  expect_consistent(m, t);

  // Vertex (i, j) is 4 j + i. Quad (0,0) is triangles 0 = (0,1,5) and 1 = (0,5,4); quad (1,0)
  // is 2 = (1,2,6) and 3 = (1,6,5).
  const auto find = [&](int a, int b) {
    for (const MeshEdge& e : t.edges) {
      if (e.v0 == a && e.v1 == b) return e;
    }
    ADD_FAILURE() << "no edge (" << a << ", " << b << ")";
    return MeshEdge{};
  };
  const MeshEdge diagonal = find(0, 5);
  EXPECT_EQ(diagonal.face0, 0);
  EXPECT_EQ(diagonal.opposite0, 1);
  EXPECT_EQ(diagonal.face1, 1);
  EXPECT_EQ(diagonal.opposite1, 4);
  const MeshEdge vertical = find(1, 5);
  EXPECT_EQ(vertical.face0, 0);
  EXPECT_EQ(vertical.opposite0, 0);
  EXPECT_EQ(vertical.face1, 3);
  EXPECT_EQ(vertical.opposite1, 6);
  EXPECT_FALSE(find(0, 1).interior());
  // An inner vertex of a grid split this way has six neighbours.
  EXPECT_EQ(neighbours(t, 5), (std::vector<int>{0, 1, 4, 6, 9, 10}));
}

TEST(Topology, ClosedCubeHasOnlyInteriorEdges) {
  const TriMesh m = cube();
  const MeshTopology t = build_topology(m);
  EXPECT_EQ(t.edges.size(), 18u);
  EXPECT_EQ(t.interior_edges.size(), 18u);
  EXPECT_EQ(m.num_vertices() - 18 + m.num_faces(), 2);  // a sphere
  expect_consistent(m, t);
}

TEST(Topology, ComponentsNumberedByLowestVertex) {
  TriMesh m = concat(grid(2, 2), square());
  // An isolated vertex after the two pieces is a component of its own.
  m.vertices.conservativeResize(m.num_vertices() + 1, 3);
  m.vertices.row(m.num_vertices() - 1) << 9, 9, 9;
  const MeshTopology t = build_topology(m);
  EXPECT_EQ(t.num_components, 3);
  for (int v = 0; v < 9; ++v) EXPECT_EQ(t.vertex_component[v], 0);
  for (int v = 9; v < 13; ++v) EXPECT_EQ(t.vertex_component[v], 1);
  EXPECT_EQ(t.vertex_component[13], 2);
  EXPECT_EQ(t.adjacency_offsets[13], t.adjacency_offsets[14]);
  expect_consistent(m, t);
}

TEST(Topology, RejectsNonManifoldEdgeAndBadIndex) {
  TriMesh fin = square();
  fin.vertices.conservativeResize(5, 3);
  fin.vertices.row(4) << 0.5, 0.5, 1.0;
  fin.faces.conservativeResize(3, 3);
  fin.faces.row(2) << 0, 2, 4;  // a third triangle on the diagonal
  EXPECT_THROW(build_topology(fin), MeshError);
  TriMesh bad = square();
  bad.faces(1, 2) = 4;
  EXPECT_THROW(build_topology(bad), MeshError);
}

TEST(Geometry, TriangleAreas) {
  TriMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 4;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 1, 3;  // legs 2 and 3 in the xy plane; legs 2 and 4 in xz
  const Eigen::VectorXd a = triangle_areas(m.vertices, m.faces);
  ASSERT_EQ(a.size(), 2);
  EXPECT_DOUBLE_EQ(a[0], 3.0);
  EXPECT_DOUBLE_EQ(a[1], 4.0);

  const TriMesh g = grid(4, 3, 0.1);
  Eigen::VectorXd out;
  triangle_areas(g.vertices, g.faces, out);
  ASSERT_EQ(out.size(), g.num_faces());
  for (int f = 0; f < out.size(); ++f) EXPECT_NEAR(out[f], 0.005, 1e-15);
  const double* storage = out.data();
  triangle_areas(g.vertices, g.faces, out);  // same size: the buffer is reused
  EXPECT_EQ(out.data(), storage);
}

TEST(Geometry, VertexNormalsAreAreaWeighted) {
  // Triangle 0 in the xy plane (area 1, normal +z), triangle 1 in the xz plane (area 0.5,
  // normal -y), sharing the edge 0-1; vertex 4 is isolated.
  TriMesh m;
  m.vertices.resize(5, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, -1, 7, 7, 7;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 1, 0, 3;
  const Points n = vertex_normals(m.vertices, m.faces);
  ASSERT_EQ(n.rows(), 5);
  const Vec3 shared = Vec3(0, -0.5, 1).normalized();
  for (const int v : {0, 1}) EXPECT_TRUE(n.row(v).transpose().isApprox(shared, 1e-12)) << v;
  EXPECT_TRUE(n.row(2).transpose().isApprox(Vec3(0, 0, 1), 1e-12));
  EXPECT_TRUE(n.row(3).transpose().isApprox(Vec3(0, -1, 0), 1e-12));
  EXPECT_EQ(n.row(4).norm(), 0.0);

  // A flat grid wound counter-clockwise from +z: every normal is +z.
  const TriMesh g = grid(3, 3, 0.2);
  Points out;
  vertex_normals(g.vertices, g.faces, out);
  for (int v = 0; v < out.rows(); ++v) {
    EXPECT_TRUE(out.row(v).transpose().isApprox(Vec3(0, 0, 1), 1e-12)) << v;
  }
}

TEST(Geometry, LumpedMassesSplitAreaEqually) {
  const TriMesh m = square();  // vertices 0 and 2 are in both triangles (area 0.5 each)
  const Eigen::VectorXd mass = lumped_masses(m.vertices, m.faces, 0.3);
  ASSERT_EQ(mass.size(), 4);
  EXPECT_NEAR(mass[0], 0.1, 1e-15);
  EXPECT_NEAR(mass[1], 0.05, 1e-15);
  EXPECT_NEAR(mass[2], 0.1, 1e-15);
  EXPECT_NEAR(mass[3], 0.05, 1e-15);

  const TriMesh g = grid(5, 4, 0.1);
  EXPECT_NEAR(lumped_masses(g.vertices, g.faces, 0.2).sum(), 0.5 * 0.4 * 0.2, 1e-14);
  EXPECT_THROW(lumped_masses(m.vertices, m.faces, 0.0), MeshError);
  EXPECT_THROW(lumped_masses(m.vertices, m.faces, std::nan("")), MeshError);
}

}  // namespace
}  // namespace hood_cloth
