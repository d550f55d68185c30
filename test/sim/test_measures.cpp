// The measures of a garment configuration the simulator reports each step: edge strain (both
// signs) and penetration, and where they are.
#include <gtest/gtest.h>

#include <cmath>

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
}

}  // namespace
}  // namespace hood_cloth
