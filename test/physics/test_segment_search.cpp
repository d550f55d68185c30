// The line search along coasting -> proposal: exact on a quadratic segment, never above either
// end, and the start for proposals that are not finite or only go uphill.
#include <gtest/gtest.h>

#include <random>

#include "hood_cloth/physics/potential.h"
#include "hood_cloth/physics/segment_search.h"
#include "physics_test_util.h"

namespace hood_cloth {
namespace {

struct FreeCloth {
  TriMesh rest = test::grid_mesh(5, 4, 0.12, 0.09);
  ClothModel cloth = ClothModel::build(rest, Material{}, {}, "cloth");
  PhysicsParams params;
  Points x_prev, x_curr, coasting;
  StepInputs inputs;
  IncrementalPotential potential{cloth, params};
  double dt = 1.0 / 30.0;

  explicit FreeCloth(double noise) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    x_curr = rest.vertices;
    for (int v = 0; v < x_curr.rows(); ++v) {
      x_curr.row(v) += noise * Vec3(u(rng), u(rng), u(rng)).transpose();
    }
    x_prev = x_curr;
    x_prev.col(0).array() -= 0.01;  // moving along +x
    inputs.x_prev = &x_prev;
    inputs.x_curr = &x_curr;
    inputs.dt = dt;
    potential.prepare(inputs);
    coasting = 2.0 * x_curr - x_prev;
  }
};

TEST(SegmentSearch, FindsTheExactMinimiserOfATranslation) {
  // A rigid translation leaves stretch and bending unchanged: along it the potential is the
  // inertia's quadratic plus gravity's linear term, minimised by the implicit-Euler fall
  // x = coasting - g dt^2 z. Proposals at half and at four times that distance: alpha 2, 1/4.
  FreeCloth s(2e-3);
  const double fall = s.params.gravity * s.dt * s.dt;
  SegmentSearch search;
  for (const auto& [scale, alpha] : {std::pair{0.5, 2.0}, std::pair{4.0, 0.25}}) {
    Points x = s.coasting;
    x.col(2).array() -= scale * fall;
    const SegmentSearchReport r = search.run(s.potential, s.coasting, &x);
    EXPECT_NEAR(r.alpha, alpha, 1e-9) << scale;
    Points expected = s.coasting;
    expected.col(2).array() -= fall;
    EXPECT_LE((x - expected).cwiseAbs().maxCoeff(), 1e-12) << scale;
    EXPECT_NEAR(r.energy, s.potential.value(x), 1e-12);
    EXPECT_EQ(r.value_evaluations, 3);
  }
}

TEST(SegmentSearch, NeverEndsAboveTheStartOrTheProposal) {
  FreeCloth s(3e-3);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  SegmentSearch search;
  for (int trial = 0; trial < 40; ++trial) {
    const double size = 1e-4 * std::pow(10.0, trial % 4);  // 0.1 mm to 10 cm
    Points x = s.coasting;
    for (int v = 0; v < x.rows(); ++v) x.row(v) += size * Vec3(n(rng), n(rng), n(rng)).transpose();
    const Points proposal = x;
    const SegmentSearchReport r = search.run(s.potential, s.coasting, &x);
    EXPECT_DOUBLE_EQ(r.start_energy, s.potential.value(s.coasting));
    EXPECT_DOUBLE_EQ(r.proposal_energy, s.potential.value(proposal));
    EXPECT_LE(r.energy, std::min(r.start_energy, r.proposal_energy)) << trial;
    EXPECT_NEAR(r.energy, s.potential.value(x), 1e-12 * std::max(1.0, std::abs(r.energy)));
    EXPECT_GE(r.alpha, 0.0);
    EXPECT_LE(r.alpha, 2.0);
    EXPECT_LE((x - (s.coasting + r.alpha * (proposal - s.coasting))).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LE(r.value_evaluations, 2 + 1 + 3);
  }
}

TEST(SegmentSearch, KeepsTheStartForUphillAndNonFiniteProposals) {
  FreeCloth s(0.0);
  const double fall = s.params.gravity * s.dt * s.dt;
  SegmentSearch search;
  Points up = s.coasting;
  up.col(2).array() += fall;  // against gravity: phi'(0) > 0
  SegmentSearchReport r = search.run(s.potential, s.coasting, &up);
  EXPECT_EQ(r.alpha, 0.0);
  EXPECT_EQ(up, s.coasting);
  EXPECT_EQ(r.value_evaluations, 2);

  Points bad = s.coasting;
  bad(3, 1) = std::numeric_limits<double>::quiet_NaN();
  r = search.run(s.potential, s.coasting, &bad);
  EXPECT_EQ(r.alpha, 0.0);
  EXPECT_EQ(bad, s.coasting);
}

TEST(SegmentSearch, RejectsBadOptionsAndShapes) {
  SegmentSearchOptions o;
  o.alpha_max = 0.5;
  EXPECT_THROW(SegmentSearch{o}, PhysicsError);
  o.alpha_max = 2.0;
  o.max_halvings = -1;
  EXPECT_THROW(SegmentSearch{o}, PhysicsError);
  FreeCloth s(0.0);
  SegmentSearch search;
  Points short_x = s.coasting.topRows(3);
  EXPECT_THROW(search.run(s.potential, s.coasting, &short_x), PhysicsError);
}

}  // namespace
}  // namespace hood_cloth
