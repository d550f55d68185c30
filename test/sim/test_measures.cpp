// The measures of a garment configuration the simulator reports each step: edge strain (both
// signs) and penetration.
#include <gtest/gtest.h>

#include "../common/grid_mesh.h"
#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/sim/simulator.h"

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

  // A collapsed edge is 100% compression.
  x = rest.vertices;
  x.row(1) = x.row(0);
  EXPECT_NEAR(edge_strain(cloth, x).compression, 1.0, 1e-12);
}

}  // namespace
}  // namespace hood_cloth
