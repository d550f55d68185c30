// The Jacobi step of the stretch, bending and gravity terms (the network's optional node
// feature): its gradient is the potential's, its diagonal the rest StVK stiffness bound.
#include <gtest/gtest.h>

#include <random>

#include "hood_cloth/physics/jacobi_step.h"
#include "hood_cloth/physics/potential.h"
#include "physics_test_util.h"

namespace hood_cloth {
namespace {

TEST(JacobiStep, StiffnessCoefficientsOfARightTriangleAreClosedForm) {
  // Legs a along x and y: grad phi = (-1/a, -1/a), (1/a, 0), (0, 1/a); area a^2 / 2.
  const double a = 0.1;
  TriMesh m;
  m.vertices.resize(3, 3);
  m.vertices << 0, 0, 0, a, 0, 0, 0, a, 0;
  m.faces.resize(1, 3);
  m.faces << 0, 1, 2;
  const Eigen::VectorXd c = jacobi_stiffness_coefficients(ClothModel::build(m, Material{}));
  ASSERT_EQ(c.size(), 3);
  EXPECT_NEAR(c[0], 0.5 * a * a * 2.0 / (a * a), 1e-12);
  EXPECT_NEAR(c[1], 0.5 * a * a / (a * a), 1e-12);
  EXPECT_NEAR(c[2], 0.5 * a * a / (a * a), 1e-12);
}

TEST(JacobiStep, IsThePotentialsGradientOverTheDiagonalBound) {
  const TriMesh rest = test::grid_mesh(5, 4, 0.12, 0.09);
  // The geometry's material differs from the step's: the step must use the step's.
  const ClothModel geometry = ClothModel::build(rest, Material{}, {}, "geometry");
  Material material;
  material.mu = 31000.0;
  material.lambda = 12000.0;
  material.bending = 4e-4;
  material.area_density = 0.3;
  const ClothModel cloth = ClothModel::build(rest, material, {}, "cloth");
  PhysicsParams params;
  params.thickness = 5e-4;
  params.gravity = 9.5;
  const double dt = 1.0 / 45.0;

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points x = rest.vertices;
  for (int v = 0; v < x.rows(); ++v) {
    x.row(v) += Vec3(4e-3 * u(rng), 4e-3 * u(rng), 6e-3 * u(rng)).transpose();
  }
  IncrementalPotential potential(cloth, params);
  StepInputs inputs;
  inputs.x_prev = &x;
  inputs.x_curr = &x;
  inputs.dt = dt;
  potential.prepare(inputs);
  Eigen::VectorXd grad;
  for (int term : {IncrementalPotential::kStretch, IncrementalPotential::kBend,
                   IncrementalPotential::kGravity}) {
    potential.term_gradient(term, x, grad);
  }

  const Eigen::VectorXd c = jacobi_stiffness_coefficients(geometry);
  Points step;
  jacobi_step(geometry, c, material, cloth.mass, params.thickness, params.gravity, dt, x, &step);
  ASSERT_EQ(step.rows(), x.rows());
  const double k = params.thickness * (2.0 * material.mu + material.lambda);
  for (int v = 0; v < x.rows(); ++v) {
    const double diagonal = cloth.mass[v] / (dt * dt) + k * c[v];
    for (int d = 0; d < 3; ++d) {
      const double expected = -grad[3 * v + d] / diagonal;
      EXPECT_NEAR(step(v, d), expected, 1e-12 * std::abs(expected) + 1e-15) << v << " " << d;
    }
  }

  // The bound is the rest Hessian's largest diagonal entry: no vertex's in-plane stretch
  // stiffness (the stretch Hessian at rest) exceeds it.
  std::vector<Eigen::Triplet<double>> entries;
  potential.term_hessian(IncrementalPotential::kStretch, rest.vertices, entries, false);
  const Eigen::MatrixXd h = test::dense(entries, 3 * static_cast<int>(x.rows()));
  for (int v = 0; v < x.rows(); ++v) {
    for (int d = 0; d < 2; ++d) EXPECT_LE(h(3 * v + d, 3 * v + d), k * c[v] * (1 + 1e-9));
  }
}

TEST(JacobiStep, RejectsMismatchedInputs) {
  const ClothModel geometry = ClothModel::build(test::grid_mesh(3, 3, 0.1, 0.1), Material{});
  const Eigen::VectorXd c = jacobi_stiffness_coefficients(geometry);
  Points step;
  const Points x = geometry.rest;
  EXPECT_THROW(
      jacobi_step(geometry, c, Material{}, Eigen::VectorXd::Ones(4), 5e-4, 9.81, 0.03, x, &step),
      PhysicsError);
  EXPECT_THROW(jacobi_step(geometry, c, Material{}, geometry.mass, 5e-4, 9.81, 0.0, x, &step),
               PhysicsError);
  EXPECT_THROW(
      jacobi_step(geometry, c, Material{}, geometry.mass, 5e-4, 9.81, 0.03, x.topRows(4), &step),
      PhysicsError);
}

}  // namespace
}  // namespace hood_cloth
