// limit_edge_stretch (physics/strain_limit.h): Provot's deformation constraints on a cloth's mesh
// edges. Cases built here: a stretched grid comes back within the bound, pinned vertices do not
// move, compressed and unstretched cloth is untouched, momentum is kept without pins, bad
// arguments are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "../common/grid_mesh.h"
#include "hood_cloth/physics/strain_limit.h"

namespace hood_cloth {
namespace {

ClothModel grid_cloth(std::vector<int> pinned = {}) {
  return ClothModel::build(testing::grid_mesh(6, 5, 0.02), Material{}, std::move(pinned));
}

double max_stretch(const ClothModel& cloth, const Points& x) {
  double worst = 0;
  for (const auto& e : cloth.topology.edges) {
    const double rest = (cloth.rest.row(e.v0) - cloth.rest.row(e.v1)).norm();
    worst = std::max(worst, (x.row(e.v0) - x.row(e.v1)).norm() / rest - 1.0);
  }
  return worst;
}

TEST(StrainLimit, AStretchedClothComesBackWithinTheBound) {
  const ClothModel cloth = grid_cloth();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  Points x = cloth.rest;
  x.col(0) *= 1.6;  // 60% along x
  for (Eigen::Index v = 0; v < x.rows(); ++v)
    x.row(v) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  const double before = max_stretch(cloth, x);
  ASSERT_GT(before, 0.5);
  const StrainLimitReport r = limit_edge_stretch(cloth, 0.1, 200, x);
  EXPECT_NEAR(r.max_stretch_before, before, 1e-12);
  EXPECT_GT(r.corrected_edges, 0);
  EXPECT_LT(r.iterations, 200);  // converged: a sweep found no edge over the bound
  EXPECT_LE(max_stretch(cloth, x), 0.1 + 1e-4);
  EXPECT_TRUE(x.allFinite());
}

TEST(StrainLimit, PinnedVerticesStayAndTheFreeOnesComeToThem) {
  const ClothModel cloth = grid_cloth({0, 5});  // two corners of the first row
  Points x = cloth.rest;
  x.col(2) -= 0.05 * x.col(1) / 0.02;  // the rows sag, the further the more: stretched along y
  x.row(0) = cloth.rest.row(0);
  x.row(5) = cloth.rest.row(5);
  const Points pinned_before = x;
  limit_edge_stretch(cloth, 0.05, 500, x);
  EXPECT_EQ(x.row(0), pinned_before.row(0));
  EXPECT_EQ(x.row(5), pinned_before.row(5));
  EXPECT_LE(max_stretch(cloth, x), 0.05 + 1e-4);
}

TEST(StrainLimit, CompressedOrRestingClothIsUntouchedAndMomentumIsKept) {
  const ClothModel cloth = grid_cloth();
  Points x = 0.8 * cloth.rest;  // every edge 20% short
  const Points compressed = x;
  StrainLimitReport r = limit_edge_stretch(cloth, 0.1, 10, x);
  EXPECT_EQ(x, compressed);
  EXPECT_EQ(r.corrected_edges, 0);
  EXPECT_EQ(r.iterations, 0);
  // Without pins the corrections are equal and opposite impulses: the centre of mass stays.
  x = cloth.rest;
  x.row(7) += Eigen::RowVector3d(0.05, -0.03, 0.04);
  const Eigen::RowVector3d centre = (cloth.mass.asDiagonal() * x).colwise().sum();
  r = limit_edge_stretch(cloth, 0.02, 100, x);
  EXPECT_GT(r.corrected_edges, 0);
  EXPECT_LT(((cloth.mass.asDiagonal() * x).colwise().sum() - centre).norm(), 1e-15);
}

TEST(StrainLimit, BadArgumentsAreRefused) {
  const ClothModel cloth = grid_cloth();
  Points x = cloth.rest;
  EXPECT_THROW(limit_edge_stretch(cloth, 0.0, 10, x), Error);
  EXPECT_THROW(limit_edge_stretch(cloth, std::nan(""), 10, x), Error);
  EXPECT_THROW(limit_edge_stretch(cloth, 0.1, 0, x), Error);
  Points wrong = x.topRows(3);
  try {
    limit_edge_stretch(cloth, 0.1, 10, wrong);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("3 x 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
