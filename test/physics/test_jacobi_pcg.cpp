// The Jacobi-preconditioned conjugate gradients on the incremental potential: the translation
// step is exact on a rigid offset, no run raises the energy or moves a pin, it converges to
// Newton's optimum, the conjugate directions beat steepest descent, and a run allocates nothing
// once its buffers are sized.
#include <gtest/gtest.h>

#include <random>

#include "../common/count_allocations.h"
#include "hood_cloth/physics/jacobi_pcg.h"
#include "hood_cloth/physics/jacobi_step.h"
#include "hood_cloth/physics/newton.h"
#include "physics_test_util.h"

namespace hood_cloth {
namespace {

// A 6 x 5 grid moving along +x, free or pinned at two corners, with no body.
struct Step {
  TriMesh rest = test::grid_mesh(6, 5, 0.15, 0.12);
  ClothModel cloth;
  Eigen::VectorXd coefficients;
  PhysicsParams params;
  Points x_prev, x_curr, coasting;
  StepInputs inputs;
  std::unique_ptr<IncrementalPotential> potential;
  double dt = 1.0 / 30.0;

  Step(double noise, std::vector<int> pinned) {
    cloth = ClothModel::build(rest, Material{}, std::move(pinned), "grid");
    coefficients = jacobi_stiffness_coefficients(cloth);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    x_curr = rest.vertices;
    for (int v = 0; v < x_curr.rows(); ++v) {
      if (!cloth.is_pinned(v)) x_curr.row(v) += noise * Vec3(u(rng), u(rng), u(rng)).transpose();
    }
    x_prev = x_curr;
    x_prev.col(0).array() -= 0.01;
    inputs.x_prev = &x_prev;
    inputs.x_curr = &x_curr;
    inputs.dt = dt;
    potential = std::make_unique<IncrementalPotential>(cloth, params);
    potential->prepare(inputs);
    coasting = 2.0 * x_curr - x_prev;
    potential->apply_pins(coasting);
  }

  Points newton_optimum() const {
    NewtonOptions o;
    o.relative_tolerance = 1e-10;
    o.max_iterations = 100;
    Points x = coasting;
    EXPECT_TRUE(NewtonSolver(o).solve(*potential, inputs, x).converged);
    return x;
  }
};

JacobiPcgOptions with_iterations(int k, bool conjugate = true) {
  JacobiPcgOptions o;
  o.iterations = k;
  o.conjugate = conjugate;
  return o;
}

TEST(JacobiPcg, TheTranslationStepRemovesARigidOffsetExactly) {
  // A flat cloth at rest shape, no pins: stretch and bending vanish under translation, so the
  // optimum is the implicit-Euler fall of coasting and a rigid offset from it is removed by the
  // first translation step alone (the inertia's Newton step in the 3 translation DOFs).
  Step s(0.0, {});
  Points optimum = s.coasting;
  optimum.col(2).array() -= s.params.gravity * s.dt * s.dt;
  Points x = optimum;
  x.rowwise() += Eigen::RowVector3d(3e-3, -2e-3, 1e-3);
  JacobiPcg pcg(with_iterations(1));
  const JacobiPcgReport r = pcg.run(*s.potential, s.coefficients, &x);
  EXPECT_LE((x - optimum).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.energy, s.potential->value(optimum), 1e-12);
  EXPECT_EQ(r.iterations, 1);

  // Without the translation step the preconditioned step barely moves a rigid offset: the
  // stiffness bound dwarfs the inertia's m / dt^2.
  JacobiPcgOptions no_translation = with_iterations(1);
  no_translation.translation = false;
  Points y = optimum;
  y.rowwise() += Eigen::RowVector3d(3e-3, -2e-3, 1e-3);
  JacobiPcg(no_translation).run(*s.potential, s.coefficients, &y);
  EXPECT_GT((y - optimum).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(JacobiPcg, NeverRaisesTheEnergyOrMovesAPin) {
  Step s(2e-3, {0, 5});
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  JacobiPcg pcg(with_iterations(5));
  for (int trial = 0; trial < 20; ++trial) {
    const double size = 1e-4 * std::pow(10.0, trial % 4);  // 0.1 mm to 10 cm
    Points x = s.coasting;
    for (int v = 0; v < x.rows(); ++v) {
      if (!s.cloth.is_pinned(v)) x.row(v) += size * Vec3(n(rng), n(rng), n(rng)).transpose();
    }
    const Points start = x;
    const JacobiPcgReport r = pcg.run(*s.potential, s.coefficients, &x);
    EXPECT_DOUBLE_EQ(r.start_energy, s.potential->value(start));
    EXPECT_LT(r.energy, r.start_energy) << trial;
    EXPECT_NEAR(r.energy, s.potential->value(x), 1e-12 * std::max(1.0, std::abs(r.energy)));
    for (int v : s.cloth.pinned) EXPECT_EQ(x.row(v), start.row(v)) << "pin " << v;
    EXPECT_GE(r.iterations, 1);
    EXPECT_LE(r.iterations, 5);
    EXPECT_GE(r.gradient_evaluations, 1);
  }
}

TEST(JacobiPcg, ConvergesToNewtonsOptimumFasterWithConjugateDirections) {
  // The cloth hanging from two corners, from coasting: r = (E - E*) / (E(coasting) - E*).
  Step s(2e-3, {0, 5});
  const Points optimum = s.newton_optimum();
  const double e_star = s.potential->value(optimum);
  const double gap = s.potential->value(s.coasting) - e_star;
  ASSERT_GT(gap, 0.0);
  const auto r_after = [&](int k, bool conjugate) {
    Points x = s.coasting;
    JacobiPcg(with_iterations(k, conjugate)).run(*s.potential, s.coefficients, &x);
    return (s.potential->value(x) - e_star) / gap;
  };
  const double r3 = r_after(3, true), r10 = r_after(10, true), r100 = r_after(100, true);
  EXPECT_LT(r3, 1.0);
  EXPECT_LT(r10, r3);
  EXPECT_LT(r100, 1e-5) << "r after 3, 10, 100: " << r3 << ", " << r10 << ", " << r100;
  EXPECT_GE(r100, -1e-9);  // never below the optimum
  EXPECT_LT(r_after(10, true), r_after(10, false));
}

TEST(JacobiPcg, BadInputIsNamedAndNonFiniteStartsAreLeftAlone) {
  EXPECT_THROW(JacobiPcg(with_iterations(0)), PhysicsError);
  EXPECT_THROW(JacobiPcg(with_iterations(101)), PhysicsError);
  JacobiPcgOptions o;
  o.alpha_max = 0.5;
  EXPECT_THROW(JacobiPcg{o}, PhysicsError);

  Step s(0.0, {});
  JacobiPcg pcg;
  Points x = s.coasting;
  try {
    const Eigen::VectorXd short_coefficients = s.coefficients.head(3);
    pcg.run(*s.potential, short_coefficients, &x);
    ADD_FAILURE() << "no PhysicsError";
  } catch (const PhysicsError& e) {
    EXPECT_NE(std::string(e.what()).find("3 stiffness coefficients for a garment of 30"),
              std::string::npos)
        << e.what();
  }
  x(4, 1) = std::numeric_limits<double>::quiet_NaN();
  const JacobiPcgReport r = pcg.run(*s.potential, s.coefficients, &x);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(std::isnan(x(4, 1)));
}

TEST(JacobiPcg, ARunAllocatesNothingOnceSized) {
  Step s(2e-3, {0, 5});
  JacobiPcg pcg(with_iterations(4));
  Points x = s.coasting;
  pcg.run(*s.potential, s.coefficients, &x);  // sizes the buffers
  x = s.coasting;
  const auto before = testing::allocations.load();
  pcg.run(*s.potential, s.coefficients, &x);
  EXPECT_EQ(testing::allocations.load(), before);
}

}  // namespace
}  // namespace hood_cloth
