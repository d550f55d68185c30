// The speed-related parts of the Newton solver keep its results: the reduced-space PSD projection
// equals the eigen-clamped element Hessian, a threaded assembly equals the serial one, CHOLMOD
// and SimplicialLDLT give the same steps, and the exact-Hessian backoff saves factorizations.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "hood_cloth/physics/newton.h"
#include "physics_test_util.h"

namespace hood_cloth {
namespace {

using test::dense;
using test::grid_mesh;

// A cloth and its potential, prepared for a step from rest (x_prev = x_curr = rest).
struct Prepared {
  ClothModel cloth;
  PhysicsParams params;
  Points x_prev, x_curr;
  std::unique_ptr<IncrementalPotential> potential;
};

std::unique_ptr<Prepared> prepare(const TriMesh& rest, std::vector<int> pinned,
                                  double bending = 1e-3) {
  auto p = std::make_unique<Prepared>();
  Material material;
  material.bending = bending;
  p->cloth = ClothModel::build(rest, material, std::move(pinned), "backend cloth");
  p->potential = std::make_unique<IncrementalPotential>(p->cloth, p->params);
  p->x_prev = rest.vertices;
  p->x_curr = rest.vertices;
  StepInputs in;
  in.x_prev = &p->x_prev;
  in.x_curr = &p->x_curr;
  p->potential->prepare(in);
  return p;
}

// The documented projection: eigen-decomposition, negative eigenvalues clamped to zero.
Eigen::MatrixXd eigen_clamped(const Eigen::MatrixXd& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
  return eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
         eig.eigenvectors().transpose();
}

// One element (a triangle for stretch, a hinge for bend) in random compressed and folded
// states: the projected term Hessian is the eigen-clamped exact one.
void expect_projection_is_eigen_clamp(const TriMesh& rest, int term) {
  auto p = prepare(rest, {});
  const int dofs = 3 * rest.num_vertices();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  int indefinite = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Points x = rest.vertices.unaryExpr([&](double c) { return 0.7 * c; });  // compressed
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] += 0.05 * u(rng);
    std::vector<Eigen::Triplet<double>> raw, projected;
    p->potential->term_hessian(term, x, raw, /*project_psd=*/false);
    p->potential->term_hessian(term, x, projected, /*project_psd=*/true);
    const Eigen::MatrixXd h = dense(raw, dofs);
    const double scale = h.cwiseAbs().maxCoeff();
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(h).eigenvalues();
    if (ev.minCoeff() < -1e-6 * scale) ++indefinite;
    EXPECT_LE((dense(projected, dofs) - eigen_clamped(h)).cwiseAbs().maxCoeff(), 1e-10 * scale)
        << IncrementalPotential::term_name(term) << " trial " << trial;
  }
  EXPECT_GE(indefinite, 5) << "the states must exercise the projection";
}

TEST(Projection, StretchBlockIsTheEigenClampedHessian) {
  TriMesh tri;
  tri.vertices.resize(3, 3);
  tri.vertices << 0, 0, 0, 0.1, 0, 0, 0.03, 0.08, 0;
  tri.faces.resize(1, 3);
  tri.faces << 0, 1, 2;
  expect_projection_is_eigen_clamp(tri, IncrementalPotential::kStretch);
}

TEST(Projection, BendBlockIsTheEigenClampedHessian) {
  TriMesh hinge;
  hinge.vertices.resize(4, 3);
  hinge.vertices << 0, 0, 0, 0.1, 0, 0, 0.05, 0.08, 0, 0.04, -0.07, 0;
  hinge.faces.resize(2, 3);
  hinge.faces << 0, 1, 2, 1, 0, 3;
  expect_projection_is_eigen_clamp(hinge, IncrementalPotential::kBend);
}

TEST(Potential, ThreadedAssemblyMatchesTheSerialOne) {
  auto p = prepare(grid_mesh(7, 6, 0.12, 0.1), {0, 6});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  const Points x = p->x_curr.unaryExpr([&](double c) { return 0.9 * c + u(rng); });
  FreeHessianPattern serial = FreeHessianPattern::build(p->cloth);
  FreeHessianPattern threaded = FreeHessianPattern::build(p->cloth);
  for (bool project : {false, true}) {
    p->potential->assemble_free_hessian(x, serial, project, 1);
    for (int threads : {2, 3}) {
      p->potential->assemble_free_hessian(x, threaded, project, threads);
      const Eigen::Map<const Eigen::VectorXd> a(serial.lower.valuePtr(), serial.lower.nonZeros());
      const Eigen::Map<const Eigen::VectorXd> b(threaded.lower.valuePtr(),
                                                threaded.lower.nonZeros());
      EXPECT_LE((a - b).cwiseAbs().maxCoeff(), 1e-13 * a.cwiseAbs().maxCoeff())
          << "project " << project << " threads " << threads;
    }
  }
  EXPECT_THROW(p->potential->assemble_free_hessian(x, threaded, true, 0), PhysicsError);
}

// Steps a cloth hanging from two corners with the given options; returns the positions.
Points hang(const NewtonOptions& options, int steps, NewtonReport* last) {
  const TriMesh rest = grid_mesh(9, 9, 0.4, 0.4);
  auto p = prepare(rest, {72, 80}, 3.96e-5);
  NewtonSolver solver(options);
  Points x;
  for (int step = 0; step < steps; ++step) {
    StepInputs in;
    in.x_prev = &p->x_prev;
    in.x_curr = &p->x_curr;
    in.dt = 1.0 / 30.0;
    p->potential->prepare(in);
    x = 2.0 * p->x_curr - p->x_prev;
    *last = solver.solve(*p->potential, in, x);
    EXPECT_TRUE(last->converged) << "step " << step;
    EXPECT_GE(last->factorizations, last->iterations);
    EXPECT_GE(last->line_search_trials, last->iterations);  // one per accepted step at least
    p->x_prev.swap(p->x_curr);
    p->x_curr = x;
  }
  return x;
}

TEST(Newton, CholmodAndSimplicialLdltTakeTheSameSteps) {
  NewtonOptions cholmod, ldlt;
  cholmod.linear_solver = NewtonLinearSolver::kCholmod;
  ldlt.linear_solver = NewtonLinearSolver::kSimplicialLDLT;
  ldlt.threads = 2;
  NewtonReport a, b;
  const Points xa = hang(cholmod, 8, &a);
  const Points xb = hang(ldlt, 8, &b);
  // Both meet |g| <= 1e-6 |g_0|; the inertia term (m / dt^2 ~ 0.4 N/m per vertex) bounds the
  // distance of each from the exact step by |g| / (m / dt^2), far below this.
  EXPECT_LE((xa - xb).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT(a.iterations, 0);
}

TEST(Newton, IndefiniteExactHessianIsRetriedWithBackoff) {
  // A cloth whose two opposite edges are pushed 30% closer in one step (and held) buckles: for a
  // few iterations the exact Hessian is indefinite. Those iterations use the projected Hessian,
  // and the exact one is only retried after waits of 1, 2, 4, ... iterations, so there are fewer
  // factorizations than the two per such iteration of trying it every time.
  const TriMesh rest = grid_mesh(12, 12, 0.3, 0.3);
  std::vector<int> pinned;
  for (int j = 0; j < 12; ++j) {
    pinned.push_back(12 * j);
    pinned.push_back(12 * j + 11);
  }
  std::sort(pinned.begin(), pinned.end());
  auto p = prepare(rest, pinned, 3.96e-5);
  Points targets = rest.vertices;
  for (int v : pinned) targets(v, 0) *= 0.7;
  StepInputs in;
  in.x_prev = &p->x_prev;
  in.x_curr = &p->x_curr;
  in.pin_targets = &targets;
  in.dt = 1.0 / 30.0;
  p->potential->prepare(in);
  NewtonSolver solver;
  int iterations = 0, projected = 0, factorizations = 0;
  for (int step = 0; step < 6; ++step) {
    p->potential->prepare(in);
    Points x = 2.0 * p->x_curr - p->x_prev;
    const NewtonReport r = solver.solve(*p->potential, in, x);
    EXPECT_TRUE(r.converged) << "step " << step << " |g| " << r.gradient_norm;
    iterations += r.iterations;
    projected += r.projected_iterations;
    factorizations += r.factorizations;
    p->x_prev.swap(p->x_curr);
    p->x_curr = x;
  }
  ASSERT_GE(projected, 4) << "the steps must be indefinite for a while";
  EXPECT_LT(factorizations, iterations + projected);
}

TEST(Newton, RejectsBadThreadCounts) {
  NewtonOptions options;
  options.threads = 0;
  EXPECT_THROW(NewtonSolver{options}, PhysicsError);
}

}  // namespace
}  // namespace hood_cloth
