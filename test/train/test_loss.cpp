// The libtorch loss against the Eigen incremental potential: value and gradient of every term,
// in double, on a bent, stretched garment in contact with a moving body.
#include <gtest/gtest.h>

#include <random>

#include "../common/grid_mesh.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/train/physics_loss.h"

namespace hood_cloth {
namespace {

struct Fixture {
  TriMesh rest = testing::grid_mesh(8, 8, 0.02, 0.0, -0.07, -0.07);
  Material material;
  ClothModel cloth;
  PhysicsParams params;
  Points x_prev, x_curr, x_next, targets;
  TriMesh body = testing::grid_mesh(6, 6, 0.08, 0.0, -0.2, -0.2);
  Points body_next;
  TriangleBVH bvh;

  Fixture() {
    material.mu = 31000;
    material.bending = 2e-4;
    cloth = ClothModel::build(rest, material, {0, 7});
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    x_curr = rest.vertices;
    for (Eigen::Index v = 0; v < x_curr.rows(); ++v) {
      x_curr(v, 2) = 0.0015 + 0.0005 * u(rng);  // within friction range of the body
      x_curr(v, 0) *= 1.03;                     // stretched
    }
    x_prev = x_curr;
    for (Eigen::Index v = 0; v < x_prev.rows(); ++v)
      x_prev.row(v) += 0.001 * Vec3(u(rng), u(rng), u(rng)).transpose();
    x_next = x_curr;
    for (Eigen::Index v = 0; v < x_next.rows(); ++v) {
      x_next.row(v) += 0.002 * Vec3(u(rng), u(rng), u(rng)).transpose();  // some go below eps
    }
    targets = x_curr;
    targets.row(7) += Eigen::RowVector3d(0, 0, 0.003);
    body_next = body.vertices;
    body_next.col(0).array() += 0.0007;
    body_next.col(2).array() += 0.0003 * body_next.col(1).array();  // tilts: normals change
    bvh = TriangleBVH(body.vertices, body.faces);
  }
  StepInputs inputs() const {
    StepInputs in;
    in.x_prev = &x_prev;
    in.x_curr = &x_curr;
    in.pin_targets = &targets;
    in.dt = 1.0 / 30.0;
    in.body.at_t = &body.vertices;
    in.body.at_next = &body_next;
    in.body.faces = &body.faces;
    in.body.bvh_at_t = &bvh;
    return in;
  }
};

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

TEST(PhysicsLoss, MatchesEigenPotentialValueAndGradientPerTerm) {
  Fixture f;
  IncrementalPotential potential(f.cloth, f.params);
  const StepInputs in = f.inputs();
  potential.prepare(in);
  // The fixture exercises every term: active contacts with and without friction.
  int active = 0, friction = 0;
  for (const Contact& k : potential.contacts()) {
    friction += k.friction ? 1 : 0;
    active += k.normal_next.dot(f.x_next.row(k.vertex).transpose() - k.point_next) <
                      f.params.collision_eps
                  ? 1
                  : 0;
  }
  ASSERT_GT(active, 5);
  ASSERT_GT(friction, 5);

  const ClothTensors ct = ClothTensors::build(f.cloth, f.params, torch::kFloat64);
  const StepTensors st = StepTensors::build(potential, torch::kFloat64);
  for (int term = 0; term < IncrementalPotential::kNumTerms; ++term) {
    torch::Tensor x = points_tensor(f.x_next, torch::kFloat64).requires_grad_(true);
    const LossTerms terms = physics_loss(ct, st, f.params, x);
    const torch::Tensor value = terms.terms[term];
    value.backward();
    const double expected = potential.term_value(term, f.x_next);
    EXPECT_NE(expected, 0.0) << IncrementalPotential::term_name(term);
    EXPECT_LT(relative(value.item<double>(), expected), 1e-6)
        << IncrementalPotential::term_name(term) << ": " << value.item<double>() << " vs "
        << expected;
    Eigen::VectorXd g;
    potential.term_gradient(term, f.x_next, g);
    const Points gt = tensor_points(x.grad());
    const Eigen::Map<const Eigen::VectorXd> gv(gt.data(), gt.size());
    EXPECT_LT((gv - g).norm() / g.norm(), 1e-6) << IncrementalPotential::term_name(term);
  }
  // And the total, as the trainer uses it.
  torch::Tensor x = points_tensor(f.x_next, torch::kFloat64).requires_grad_(true);
  const torch::Tensor total = physics_loss(ct, st, f.params, x).total();
  total.backward();
  Eigen::VectorXd g;
  const double expected = potential.gradient(f.x_next, g);
  EXPECT_LT(relative(total.item<double>(), expected), 1e-6);
  const Points gt = tensor_points(x.grad());
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(gt.data(), gt.size()) - g).norm() / g.norm(), 1e-6);
}

TEST(PhysicsLoss, CollisionWeightIsReadAtEvaluation) {
  Fixture f;
  IncrementalPotential potential(f.cloth, f.params);
  potential.prepare(f.inputs());
  const ClothTensors ct = ClothTensors::build(f.cloth, f.params, torch::kFloat64);
  const StepTensors st = StepTensors::build(potential, torch::kFloat64);
  const torch::Tensor x = points_tensor(f.x_next, torch::kFloat64);
  PhysicsParams p = f.params;
  const double a =
      physics_loss(ct, st, p, x).terms[IncrementalPotential::kCollision].item<double>();
  p.collision_weight *= 0.01;
  const double b =
      physics_loss(ct, st, p, x).terms[IncrementalPotential::kCollision].item<double>();
  EXPECT_NEAR(b, 0.01 * a, 1e-12 * a);
}

TEST(PhysicsLoss, DegenerateHingesKeepGradientsFiniteAndMatchElsewhere) {
  Fixture f;
  // Collapse an edge: the hinges around it are singular (zero-length edge, zero-area faces).
  Points x = f.x_next;
  x.row(9) = x.row(8);
  {
    IncrementalPotential potential(f.cloth, f.params);
    potential.prepare(f.inputs());
    const ClothTensors ct = ClothTensors::build(f.cloth, f.params, torch::kFloat64);
    const StepTensors st = StepTensors::build(potential, torch::kFloat64);
    torch::Tensor xt = points_tensor(x, torch::kFloat64).requires_grad_(true);
    const torch::Tensor total = physics_loss(ct, st, f.params, xt).total();
    total.backward();
    EXPECT_TRUE(std::isfinite(total.item<double>()));
    EXPECT_TRUE(torch::isfinite(xt.grad()).all().item<bool>());
  }
  // The angle of a singular hinge is atan2 of signed zeros (0 or pi, by rounding), so compare
  // the rest: with the singular hinges' weights zeroed both sides agree again.
  ClothModel cloth = f.cloth;
  for (size_t h = 0; h < cloth.hinges.size(); ++h) {
    for (int v : cloth.hinges[h]) {
      if (v == 8 || v == 9) cloth.hinge_weight[static_cast<Eigen::Index>(h)] = 0.0;
    }
  }
  IncrementalPotential potential(cloth, f.params);
  potential.prepare(f.inputs());
  const ClothTensors ct = ClothTensors::build(cloth, f.params, torch::kFloat64);
  const StepTensors st = StepTensors::build(potential, torch::kFloat64);
  torch::Tensor xt = points_tensor(x, torch::kFloat64).requires_grad_(true);
  const torch::Tensor bend = physics_loss(ct, st, f.params, xt).terms[IncrementalPotential::kBend];
  bend.backward();
  EXPECT_LT(relative(bend.item<double>(), potential.term_value(IncrementalPotential::kBend, x)),
            1e-6);
  Eigen::VectorXd g;
  potential.term_gradient(IncrementalPotential::kBend, x, g);
  const Points gt = tensor_points(xt.grad());
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(gt.data(), gt.size()) - g).norm() / g.norm(), 1e-6);
}

TEST(PhysicsLoss, UnpreparedPotentialIsRejected) {
  Fixture f;
  IncrementalPotential potential(f.cloth, f.params);
  EXPECT_THROW(StepTensors::build(potential, torch::kFloat64), PhysicsError);
}

}  // namespace
}  // namespace hood_cloth
