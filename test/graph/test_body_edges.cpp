// Body edges against brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hood_cloth/graph/body_edges.h"

namespace hood_cloth {
namespace {

TEST(BodyEdges, MatchBruteForce) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  Points body(3000, 3), garment(2000, 3);
  for (int i = 0; i < body.rows(); ++i) body.row(i) << u(rng), u(rng), u(rng);
  for (int i = 0; i < garment.rows(); ++i) garment.row(i) << u(rng), u(rng), 1.2 * u(rng);
  const PointGrid grid(body, kBodyEdgeRadius);
  BodyEdges edges;
  for (double radius : {0.01, kBodyEdgeRadius, 0.05}) {
    find_body_edges(garment, grid, radius, &edges);  // reuses `edges` across radii
    ASSERT_EQ(edges.garment.size(), edges.body.size());
    int k = 0;
    for (int g = 0; g < garment.rows(); ++g) {
      int best = -1;
      double best_d = radius;
      for (int b = 0; b < body.rows(); ++b) {
        const double d = (garment.row(g) - body.row(b)).norm();
        if (d <= best_d && (best < 0 || d < best_d)) best = b, best_d = d;
      }
      if (best < 0) continue;
      ASSERT_LT(k, edges.size());
      EXPECT_EQ(edges.garment[k], g);
      EXPECT_EQ(edges.body[k], best);
      ++k;
    }
    EXPECT_EQ(k, edges.size()) << "radius " << radius;
    EXPECT_GT(k, 0);
    EXPECT_LT(k, garment.rows());
  }
}

TEST(BodyEdges, RadiusIsInclusiveAndDefaultsToThreeCentimetres) {
  Points body(2, 3);
  body << 0, 0, 0, 1, 0, 0;
  Points garment(3, 3);
  garment << 0, 0, 0.03, 1, 0, std::nextafter(0.03, 1.0), 0.5, 0, 0;
  const PointGrid grid(body, 0.03);
  const BodyEdges edges = find_body_edges(garment, grid);
  EXPECT_EQ(edges.garment, std::vector<int>{0});
  EXPECT_EQ(edges.body, std::vector<int>{0});
  EXPECT_EQ(find_body_edges(garment, grid, 0.5).size(), 3);
  EXPECT_EQ(find_body_edges(Points(0, 3), grid).size(), 0);
  EXPECT_THROW(find_body_edges(garment, grid, -1.0), Error);
}

}  // namespace
}  // namespace hood_cloth
