// The measures of a garment configuration the simulator reports each step: edge strain (both
// signs) and penetration, and where they are.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../common/grid_mesh.h"
#include "../common/small_meshes.h"
#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/sim/simulator.h"
#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {
namespace {

TEST(Measures, EdgeStrainSplitsStretchFromCompression) {
  const TriMesh rest = testing::grid_mesh(2, 2, 0.1);  // 4 vertices, 5 edges
  const ClothModel cloth = ClothModel::build(rest, Material{}, {}, "square");
  Points x = rest.vertices;
  EXPECT_EQ(edge_strain(cloth, x).stretch, 0.0);
  EXPECT_EQ(edge_strain(cloth, x).compression, 0.0);

  // Stretch x by 30% and squash y to 60%: the x edges stretch 30%, the y edges shorten 40%.
  x.col(0) *= 1.3;
  x.col(1) *= 0.6;
  const EdgeStrain s = edge_strain(cloth, x);
  EXPECT_NEAR(s.stretch, 0.3, 1e-12);
  EXPECT_NEAR(s.compression, 0.4, 1e-12);
  EXPECT_NEAR(max_edge_strain(cloth, x), 0.4, 1e-12);
  EXPECT_EQ(s.max(), max_edge_strain(cloth, x));

  // Where: an x edge and a y edge.
  const auto& edges = cloth.topology.edges;
  ASSERT_GE(s.stretch_edge, 0);
  ASSERT_GE(s.compression_edge, 0);
  const auto along = [&](int edge, int axis) {
    const auto& e = edges[static_cast<size_t>(edge)];
    return std::abs(rest.vertices(e.v0, axis) - rest.vertices(e.v1, axis)) > 1e-9;
  };
  EXPECT_TRUE(along(s.stretch_edge, 0) && !along(s.stretch_edge, 1));
  EXPECT_TRUE(along(s.compression_edge, 1) && !along(s.compression_edge, 0));
  EXPECT_EQ(edge_strain(cloth, rest.vertices).stretch_edge, -1);  // none stretched at rest

  // A collapsed edge is 100% compression.
  x = rest.vertices;
  x.row(1) = x.row(0);
  EXPECT_NEAR(edge_strain(cloth, x).compression, 1.0, 1e-12);
}

TEST(Measures, DeepestPenetrationNamesTheVertex) {
  const TriMesh body = testing::tetrahedron();
  const TriangleBVH bvh(body.vertices, body.faces);
  Points x(3, 3);
  x << 2, 2, 2,        // outside
      0.2, 0.05, 0.3,  // 5 cm inside (nearest the y = 0 face)
      0.1, 0.1, 0.1;   // 10 cm inside
  const Penetration p = deepest_penetration(x, bvh, 1.0);
  EXPECT_NEAR(p.depth, 0.1, 1e-12);
  EXPECT_EQ(p.vertex, 2);
  EXPECT_EQ(max_penetration(x, bvh, 1.0), p.depth);
  EXPECT_EQ(count_inside(x, bvh, 1.0), 2);
  const Penetration none = deepest_penetration(x.topRows(1), bvh, 1.0);
  EXPECT_EQ(none.depth, 0.0);
  EXPECT_EQ(none.vertex, -1);

  // Over the free vertices only: with vertex 2 pinned, vertex 1 is the deepest a solver moves.
  TriMesh cloth_mesh;
  cloth_mesh.vertices = x;
  cloth_mesh.faces.resize(1, 3);
  cloth_mesh.faces << 0, 1, 2;
  const ClothModel pinned_2 = ClothModel::build(cloth_mesh, Material{}, {2}, "triangle");
  Penetration free;
  const Penetration all = deepest_penetration(x, bvh, 1.0, &pinned_2, &free);
  EXPECT_EQ(all.vertex, 2);
  EXPECT_EQ(free.vertex, 1);
  EXPECT_NEAR(free.depth, 0.05, 1e-12);
  const ClothModel pinned_1_2 = ClothModel::build(cloth_mesh, Material{}, {1, 2}, "triangle");
  deepest_penetration(x, bvh, 1.0, &pinned_1_2, &free);
  EXPECT_EQ(free.vertex, -1);
  EXPECT_EQ(free.depth, 0.0);
}

TEST(Measures, NearestBodyLinkNamesTheLinkAndTheSignedDistance) {
  // Two unit tetrahedra as one body, the second shifted 5 m along x: links 0 and 1.
  const TriMesh tet = testing::tetrahedron();
  const int n = static_cast<int>(tet.vertices.rows());
  Points vertices(2 * n, 3);
  vertices << tet.vertices, tet.vertices.rowwise() + Eigen::RowVector3d(5, 0, 0);
  Triangles faces(2 * tet.faces.rows(), 3);
  faces << tet.faces, tet.faces.array() + n;
  std::vector<int> vertex_link(static_cast<size_t>(2 * n), 0);
  std::fill(vertex_link.begin() + n, vertex_link.end(), 1);
  const TriangleBVH bvh(vertices, faces);

  const NearestLink inside = nearest_body_link(Vec3(5.1, 0.1, 0.1), bvh, vertex_link, 0.5);
  EXPECT_GE(inside.face, static_cast<int>(tet.faces.rows()));  // a face of the second one
  EXPECT_EQ(inside.link, 1);
  EXPECT_NEAR(inside.distance, -0.1, 1e-12);
  const NearestLink outside = nearest_body_link(Vec3(0.2, 0.2, -0.03), bvh, vertex_link, 0.5);
  EXPECT_EQ(outside.link, 0);
  EXPECT_NEAR(outside.distance, 0.03, 1e-12);  // below the z = 0 face, outward
  const NearestLink far = nearest_body_link(Vec3(2.5, 0, 0), bvh, vertex_link, 0.5);
  EXPECT_EQ(far.face, -1);
  EXPECT_EQ(far.link, -1);
  EXPECT_EQ(far.distance, 0.0);
  // A body without links (given as meshes): the face and distance, no link.
  const NearestLink unnamed = nearest_body_link(Vec3(5.1, 0.1, 0.1), bvh, {}, 0.5);
  EXPECT_GE(unnamed.face, 0);
  EXPECT_EQ(unnamed.link, -1);
  EXPECT_NEAR(unnamed.distance, -0.1, 1e-12);
}

}  // namespace
}  // namespace hood_cloth
