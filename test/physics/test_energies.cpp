// Energy terms of the incremental potential: gradients and Hessians against finite differences,
// PSD projection, closed-form values, the free-DOF Hessian pattern, input validation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <memory>
#include <random>
#include <string>

#include "hood_cloth/physics/potential.h"
#include "hood_cloth/spatial/triangle_bvh.h"
#include "physics_test_util.h"

namespace hood_cloth {
namespace {

using test::dense;
using test::grid_mesh;

constexpr double kPi = 3.14159265358979323846;

Vec3 rotate_about_y(const Vec3& p, double angle) {
  return Vec3(std::cos(angle) * p.x() - std::sin(angle) * p.z(), p.y(),
              std::sin(angle) * p.x() + std::cos(angle) * p.z());
}

// A 5x5 cloth (0.1 m square) in some configuration above a two-triangle body that moves during
// the step, with enough vertices within collision_eps and friction_radius for every term to act.
// Held by pointer: the potential refers to the arrays.
struct Scene {
  ClothModel cloth;
  PhysicsParams params;
  Points x_prev, x_curr, x;
  Points body_t, body_next;
  Triangles body_faces;
  TriangleBVH bvh;
  StepInputs inputs;
  std::unique_ptr<IncrementalPotential> potential;
};

enum class Shape { kFlat, kCurved, kFolded, kInverted };

std::unique_ptr<Scene> make_scene(Shape shape, unsigned seed, std::vector<int> pinned = {}) {
  auto s = std::make_unique<Scene>();
  const TriMesh rest = grid_mesh(5, 5, 0.1, 0.1);
  Material material;
  material.bending = 1e-3;  // large enough to matter next to stretch in the tests
  s->cloth = ClothModel::build(rest, material, std::move(pinned), "fd cloth");
  s->params.collision_eps = 3e-3;
  s->params.friction_radius = 3e-3;
  s->params.friction_smoothing = 1e-3;

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points base = rest.vertices;
  for (int v = 0; v < base.rows(); ++v) {
    Vec3 p = base.row(v).transpose();
    switch (shape) {
      case Shape::kFlat:  // in-plane stretch and shear, z = 0
        p = Vec3(1.1 * p.x() + 0.2 * p.y(), 0.95 * p.y(), 0.0);
        p.head<2>() += 2e-3 * Vec3(u(rng), u(rng), 0.0).head<2>();
        break;
      case Shape::kCurved:
        p.z() += 5e-3 * u(rng);
        p.head<2>() += 2e-3 * Vec3(u(rng), u(rng), 0.0).head<2>();
        break;
      case Shape::kFolded:  // right half folded up by 170 degrees about the line x = 0
        if (p.x() > 1e-9) p = rotate_about_y(p, 170.0 * kPi / 180.0);
        p += 1e-3 * Vec3(u(rng), u(rng), u(rng));
        break;
      case Shape::kInverted:  // the centre vertex pushed across its right neighbour
        if (v == 12) p += Vec3(0.04, 0.004, 0.003);
        p += 1e-3 * Vec3(u(rng), u(rng), u(rng));
        break;
    }
    base.row(v) = p.transpose();
  }
  s->x_curr = base;
  s->x_prev = base;
  s->x = base;
  for (int v = 0; v < base.rows(); ++v) {
    s->x_prev.row(v) -= 2e-3 * Vec3(u(rng), u(rng), u(rng)).transpose();
    s->x.row(v) += 1e-3 * Vec3(u(rng), u(rng), u(rng)).transpose();
  }

  // Body: a large, slightly tilted quad 1.2 mm below the lowest vertex at t; at t+1 it has moved
  // and tilted a little more.
  const double zb = base.col(2).minCoeff() - 1.2e-3;
  s->body_t.resize(4, 3);
  s->body_t << -0.2, -0.2, zb - 2e-3, 0.2, -0.2, zb + 1e-3, 0.2, 0.2, zb, -0.2, 0.2, zb - 1e-3;
  s->body_faces.resize(2, 3);
  s->body_faces << 0, 1, 2, 0, 2, 3;
  s->body_next = s->body_t;
  for (int v = 0; v < 4; ++v) {
    s->body_next.row(v) += Vec3(1e-3, -5e-4, 4e-4 + 5e-4 * v).transpose();
  }
  s->bvh = TriangleBVH(s->body_t, s->body_faces);

  s->inputs.x_prev = &s->x_prev;
  s->inputs.x_curr = &s->x_curr;
  s->inputs.body.at_t = &s->body_t;
  s->inputs.body.at_next = &s->body_next;
  s->inputs.body.faces = &s->body_faces;
  s->inputs.body.bvh_at_t = &s->bvh;
  s->inputs.dt = 1.0 / 30.0;
  s->potential = std::make_unique<IncrementalPotential>(s->cloth, s->params);
  s->potential->prepare(s->inputs);
  return s;
}

const char* shape_name(Shape s) {
  switch (s) {
    case Shape::kFlat:
      return "flat";
    case Shape::kCurved:
      return "curved";
    case Shape::kFolded:
      return "folded";
    case Shape::kInverted:
      return "inverted";
  }
  return "?";
}

class TermDerivatives : public ::testing::TestWithParam<Shape> {};

TEST_P(TermDerivatives, GradientAndHessianMatchFiniteDifferences) {
  for (unsigned seed : {1u, 2u}) {
    const auto s = make_scene(GetParam(), seed);
    const IncrementalPotential& pot = *s->potential;
    const int dofs = 3 * s->cloth.num_vertices();

    // Every term must act somewhere in the scene, else the check proves nothing.
    int penetrating = 0, sliding = 0;
    for (const Contact& k : pot.contacts()) {
      const double d = k.normal_next.dot(s->x.row(k.vertex).transpose() - k.point_next);
      penetrating += d < s->params.collision_eps;
      sliding += k.friction;
    }
    ASSERT_GT(penetrating, 0);
    ASSERT_GT(sliding, 0);

    for (int term = 0; term < IncrementalPotential::kNumTerms; ++term) {
      SCOPED_TRACE(std::string(shape_name(GetParam())) + " seed " + std::to_string(seed) +
                   " term " + IncrementalPotential::term_name(term));
      const double h = 1e-7;
      Eigen::VectorXd grad;
      pot.term_gradient(term, s->x, grad);
      ASSERT_EQ(grad.size(), dofs);
      const Eigen::VectorXd fd =
          test::fd_gradient([&](const Points& y) { return pot.term_value(term, y); }, s->x, h);
      const double gscale = std::max(grad.cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((grad - fd).cwiseAbs().maxCoeff(), 1e-6 * gscale) << "analytic\n"
                                                                  << grad.transpose() << "\nfd\n"
                                                                  << fd.transpose();

      std::vector<Eigen::Triplet<double>> entries;
      pot.term_hessian(term, s->x, entries, /*project_psd=*/false);
      const Eigen::MatrixXd hess = dense(entries, dofs);
      const Eigen::MatrixXd fd_hess = test::fd_jacobian(
          [&](const Points& y) {
            Eigen::VectorXd g;
            pot.term_gradient(term, y, g);
            return g;
          },
          s->x, h);
      const double hscale = std::max(hess.cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((hess - fd_hess).cwiseAbs().maxCoeff(), 1e-5 * hscale);
      EXPECT_LE((hess - hess.transpose()).cwiseAbs().maxCoeff(), 1e-12 * hscale);
    }
  }
}

TEST_P(TermDerivatives, ProjectedHessiansArePositiveSemiDefinite) {
  const auto s = make_scene(GetParam(), 3);
  const IncrementalPotential& pot = *s->potential;
  const int dofs = 3 * s->cloth.num_vertices();
  std::vector<Eigen::Triplet<double>> all;
  for (int term = 0; term < IncrementalPotential::kNumTerms; ++term) {
    SCOPED_TRACE(IncrementalPotential::term_name(term));
    std::vector<Eigen::Triplet<double>> entries;
    pot.term_hessian(term, s->x, entries, /*project_psd=*/true);
    all.insert(all.end(), entries.begin(), entries.end());
    const Eigen::MatrixXd h = dense(entries, dofs);
    if (h.cwiseAbs().maxCoeff() == 0.0) continue;  // gravity
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(h).eigenvalues();
    EXPECT_GE(ev.minCoeff(), -1e-10 * ev.cwiseAbs().maxCoeff());
  }
  const Eigen::VectorXd ev =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense(all, dofs)).eigenvalues();
  EXPECT_GT(ev.minCoeff(), 0.0);  // inertia makes the total positive definite
}

INSTANTIATE_TEST_SUITE_P(Shapes, TermDerivatives,
                         ::testing::Values(Shape::kFlat, Shape::kCurved, Shape::kFolded,
                                           Shape::kInverted),
                         [](const ::testing::TestParamInfo<Shape>& param_info) {
                           return std::string(shape_name(param_info.param));
                         });

TEST(Projection, ChangesIndefiniteElementHessians) {
  // Folded and inverted states have indefinite stretch and bend Hessians: the projection is not
  // a no-op there.
  for (Shape shape : {Shape::kFolded, Shape::kInverted}) {
    const auto s = make_scene(shape, 4);
    const int dofs = 3 * s->cloth.num_vertices();
    for (int term : {IncrementalPotential::kStretch, IncrementalPotential::kBend}) {
      std::vector<Eigen::Triplet<double>> raw;
      s->potential->term_hessian(term, s->x, raw, false);
      const Eigen::VectorXd ev =
          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense(raw, dofs)).eigenvalues();
      EXPECT_LT(ev.minCoeff(), -1e-6 * ev.cwiseAbs().maxCoeff())
          << shape_name(shape) << " " << IncrementalPotential::term_name(term);
    }
  }
}

TEST(Potential, TotalsAreTheSumsOfTheTerms) {
  const auto s = make_scene(Shape::kCurved, 5);
  const IncrementalPotential& pot = *s->potential;
  const int dofs = 3 * s->cloth.num_vertices();
  EnergyTerms terms;
  const double total = pot.value(s->x, &terms);
  double sum = 0.0;
  Eigen::VectorXd grad_sum = Eigen::VectorXd::Zero(dofs);
  std::vector<Eigen::Triplet<double>> entries;
  for (int t = 0; t < IncrementalPotential::kNumTerms; ++t) {
    EXPECT_DOUBLE_EQ(terms[t], pot.term_value(t, s->x));
    sum += terms[t];
    pot.term_gradient(t, s->x, grad_sum);
    pot.term_hessian(t, s->x, entries, true);
  }
  EXPECT_NEAR(total, sum, 1e-15 * std::abs(sum));
  EXPECT_NEAR(terms.total(), total, 1e-15 * std::abs(sum));
  Eigen::VectorXd grad;
  EXPECT_NEAR(pot.gradient(s->x, grad), total, 1e-15 * std::abs(sum));
  EXPECT_LE((grad - grad_sum).cwiseAbs().maxCoeff(), 1e-12 * grad.cwiseAbs().maxCoeff());
  Eigen::SparseMatrix<double> hess;
  pot.hessian(s->x, hess, true);
  const Eigen::MatrixXd expected = dense(entries, dofs);
  EXPECT_LE((Eigen::MatrixXd(hess) - expected).cwiseAbs().maxCoeff(),
            1e-12 * expected.cwiseAbs().maxCoeff());
}

TEST(Potential, FreeHessianPatternMatchesTheFullHessian) {
  const std::vector<int> pinned = {0, 4, 12};
  const auto s = make_scene(Shape::kFolded, 6, pinned);
  const IncrementalPotential& pot = *s->potential;
  FreeHessianPattern pattern = FreeHessianPattern::build(s->cloth);
  ASSERT_EQ(pattern.num_free, s->cloth.num_vertices() - 3);
  for (bool project : {false, true}) {
    Eigen::SparseMatrix<double> full;
    pot.hessian(s->x, full, project);
    pot.assemble_free_hessian(s->x, pattern, project);
    const Eigen::MatrixXd f(full);
    const Eigen::MatrixXd lower(pattern.lower);
    for (int a = 0; a < s->cloth.num_vertices(); ++a) {
      for (int b = 0; b < s->cloth.num_vertices(); ++b) {
        const int ra = pattern.free_index[a], rb = pattern.free_index[b];
        if (ra < 0 || rb < 0) continue;
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            const int r = 3 * ra + i, c = 3 * rb + j;
            if (r < c) continue;
            EXPECT_NEAR(lower(r, c), f(3 * a + i, 3 * b + j), 1e-12 * f.cwiseAbs().maxCoeff());
          }
        }
      }
    }
    EXPECT_EQ(Eigen::MatrixXd(lower.triangularView<Eigen::StrictlyUpper>()).cwiseAbs().maxCoeff(),
              0.0);
  }
}

TEST(Stretch, UniaxialStretchMatchesClosedFormStVK) {
  // A right triangle, rotated out of the xy-plane at rest, stretched by s along its first leg
  // and then rigidly moved: E = A h (mu + lambda / 2) ((s^2 - 1) / 2)^2.
  const Mat3 r0 = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Mat3 r1 = Eigen::AngleAxisd(-1.9, Vec3(-2, 1, 0.5).normalized()).toRotationMatrix();
  const Vec3 t1(0.3, -0.2, 1.0);
  const double a = 0.12, b = 0.08;
  TriMesh rest;
  rest.vertices.resize(3, 3);
  rest.faces.resize(1, 3);
  rest.faces << 0, 1, 2;
  const Vec3 local[3] = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(0, b, 0)};
  for (int v = 0; v < 3; ++v) rest.vertices.row(v) = (r0 * local[v]).transpose();
  Material material;
  const ClothModel cloth = ClothModel::build(rest, material, {}, "triangle");
  PhysicsParams params;
  IncrementalPotential pot(cloth, params);
  StepInputs in;
  in.x_prev = &rest.vertices;
  in.x_curr = &rest.vertices;
  pot.prepare(in);
  EXPECT_NEAR(cloth.rest_area[0], 0.5 * a * b, 1e-15);
  for (double s : {0.8, 1.0, 1.05, 1.5}) {
    Points x(3, 3);
    for (int v = 0; v < 3; ++v) {
      x.row(v) = (r1 * Vec3(s * local[v].x(), local[v].y(), 0.0) + t1).transpose();
    }
    const double strain = 0.5 * (s * s - 1.0);
    const double expected =
        0.5 * a * b * params.thickness * (material.mu + 0.5 * material.lambda) * strain * strain;
    EXPECT_NEAR(pot.term_value(IncrementalPotential::kStretch, x), expected,
                1e-12 * std::max(expected, 1e-12))
        << "s = " << s;
  }
}

TEST(Bend, HingeAtAngleMatchesClosedForm) {
  // Two unit right triangles sharing the edge (0,0,0)-(L,0,0); the second face rotated about
  // the edge by phi: theta = +-phi, E = k l^2 / (4 (A0 + A1)) phi^2 / 2 with rest areas.
  TriMesh rest;
  rest.vertices.resize(4, 3);
  rest.vertices << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0;
  rest.faces.resize(2, 3);
  rest.faces << 0, 1, 2, 1, 0, 3;
  Material material;
  const ClothModel cloth = ClothModel::build(rest, material, {}, "hinge");
  ASSERT_EQ(cloth.hinges.size(), 1u);
  PhysicsParams params;
  IncrementalPotential pot(cloth, params);
  StepInputs in;
  in.x_prev = &rest.vertices;
  in.x_curr = &rest.vertices;
  pot.prepare(in);
  EXPECT_NEAR(pot.term_value(IncrementalPotential::kBend, rest.vertices), 0.0, 1e-20);
  for (double len : {1.0, 2.0}) {
    for (double phi : {0.3, 1.5, -2.0, 2.9, 3.1}) {
      Points x(4, 3);
      x << 0, 0, 0, len, 0, 0, 0.5 * len, 1, 0, 0.5 * len, -std::cos(phi), std::sin(phi);
      const double expected = material.bending * len * len / (4.0 * (0.5 + 0.5)) * phi * phi / 2;
      EXPECT_NEAR(pot.term_value(IncrementalPotential::kBend, x), expected, 1e-12 * expected)
          << "phi " << phi << " len " << len;
    }
  }
}

TEST(Bend, DegenerateAndFullyFoldedHingesStayFinite) {
  TriMesh rest;
  rest.vertices.resize(4, 3);
  rest.vertices << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0;
  rest.faces.resize(2, 3);
  rest.faces << 0, 1, 2, 1, 0, 3;
  const ClothModel cloth = ClothModel::build(rest, Material{}, {}, "hinge");
  IncrementalPotential pot(cloth, PhysicsParams{});
  StepInputs in;
  in.x_prev = &rest.vertices;
  in.x_curr = &rest.vertices;
  pot.prepare(in);
  std::vector<Points> cases;
  Points x(4, 3);
  x << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, 1, 0;  // fully folded: theta = pi
  cases.push_back(x);
  x << 0, 0, 0, 1, 0, 0, 0.5, 0, 0, 0.5, -1, 0;  // face A collapsed onto the edge
  cases.push_back(x);
  x << 0, 0, 0, 0, 0, 0, 0.5, 1, 0, 0.5, -1, 0;  // zero-length edge
  cases.push_back(x);
  x.setZero();  // everything at one point
  cases.push_back(x);
  for (const Points& c : cases) {
    EXPECT_TRUE(std::isfinite(pot.term_value(IncrementalPotential::kBend, c)));
    Eigen::VectorXd g;
    pot.term_gradient(IncrementalPotential::kBend, c, g);
    EXPECT_TRUE(g.allFinite());
    for (bool project : {false, true}) {
      std::vector<Eigen::Triplet<double>> entries;
      pot.term_hessian(IncrementalPotential::kBend, c, entries, project);
      EXPECT_TRUE(dense(entries, 12).allFinite());
    }
  }
  // Folded flat, theta = pi: the energy is the closed form's at pi.
  EXPECT_NEAR(pot.term_value(IncrementalPotential::kBend, cases[0]),
              Material{}.bending / 4.0 * kPi * kPi / 2.0, 1e-15);
}

TEST(ClothModel, RejectsBadInput) {
  const TriMesh good = grid_mesh(3, 3, 0.1, 0.1);
  EXPECT_THROW(ClothModel::build(good, Material{}, {9}), PhysicsError);
  EXPECT_THROW(ClothModel::build(good, Material{}, {-1}), PhysicsError);
  Material bad_material;
  bad_material.mu = -1.0;
  EXPECT_THROW(ClothModel::build(good, bad_material), PhysicsError);
  TriMesh degenerate = good;
  degenerate.vertices.row(1) = 0.5 * (degenerate.vertices.row(0) + degenerate.vertices.row(4));
  try {
    ClothModel::build(degenerate, Material{}, {}, "shirt");
    ADD_FAILURE() << "no throw";
  } catch (const PhysicsError& e) {
    EXPECT_NE(std::string(e.what()).find("shirt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos) << e.what();
  }
  TriMesh flipped = good;
  flipped.faces.row(0) =
      Eigen::RowVector3i(flipped.faces(0, 0), flipped.faces(0, 2), flipped.faces(0, 1));
  EXPECT_THROW(ClothModel::build(flipped, Material{}), PhysicsError);
  TriMesh nan = good;
  nan.vertices(2, 1) = std::nan("");
  EXPECT_THROW(ClothModel::build(nan, Material{}), PhysicsError);
  TriMesh lonely = good;
  lonely.vertices.conservativeResize(10, 3);
  lonely.vertices.row(9) << 1, 1, 1;
  EXPECT_THROW(ClothModel::build(lonely, Material{}), PhysicsError);

  const ClothModel cloth = ClothModel::build(good, Material{}, {8, 0, 8});
  EXPECT_EQ(cloth.pinned, (std::vector<int>{0, 8}));
  EXPECT_TRUE(cloth.is_pinned(8));
  EXPECT_FALSE(cloth.is_pinned(4));
  EXPECT_NEAR(cloth.mass.sum(), 0.01 * Material{}.area_density, 1e-15);
  EXPECT_EQ(cloth.hinges.size(), 8u);  // interior edges of a 3x3 grid
}

TEST(Potential, RejectsBadInputs) {
  const TriMesh mesh = grid_mesh(3, 3, 0.1, 0.1);
  const ClothModel cloth = ClothModel::build(mesh, Material{}, {0});
  PhysicsParams bad;
  bad.friction_smoothing = 0.0;
  EXPECT_THROW(IncrementalPotential(cloth, bad), PhysicsError);
  bad = PhysicsParams{};
  bad.contact_search_radius = 1e-3;  // below collision_eps
  EXPECT_THROW(IncrementalPotential(cloth, bad), PhysicsError);

  IncrementalPotential pot(cloth, PhysicsParams{});
  EXPECT_THROW(pot.value(mesh.vertices), PhysicsError);  // not prepared
  StepInputs in;
  EXPECT_THROW(pot.prepare(in), PhysicsError);  // null
  Points short_x = mesh.vertices.topRows(5);
  in.x_prev = &mesh.vertices;
  in.x_curr = &short_x;
  EXPECT_THROW(pot.prepare(in), PhysicsError);
  in.x_curr = &mesh.vertices;
  in.dt = 0.0;
  EXPECT_THROW(pot.prepare(in), PhysicsError);
  in.dt = 0.01;
  Points body(3, 3);
  body << 0, 0, -1, 1, 0, -1, 0, 1, -1;
  Triangles body_faces(1, 3);
  body_faces << 0, 1, 2;
  in.body.at_t = &body;
  in.body.at_next = &body;
  in.body.faces = &body_faces;
  EXPECT_THROW(pot.prepare(in), PhysicsError);  // no BVH
  Points moved = body;
  moved(0, 0) += 0.1;
  const TriangleBVH stale(moved, body_faces);
  in.body.bvh_at_t = &stale;
  EXPECT_THROW(pot.prepare(in), PhysicsError);  // BVH not on at_t
  const TriangleBVH bvh(body, body_faces);
  in.body.bvh_at_t = &bvh;
  pot.prepare(in);
  EXPECT_THROW(pot.value(short_x), PhysicsError);
  EXPECT_THROW(pot.term_value(IncrementalPotential::kNumTerms, mesh.vertices), PhysicsError);
  EXPECT_THROW(IncrementalPotential::term_name(-1), PhysicsError);
  EXPECT_TRUE(pot.contacts().empty());  // body 1 m below: out of the search radius
  FreeHessianPattern other = FreeHessianPattern::build(ClothModel::build(mesh, Material{}));
  EXPECT_THROW(pot.assemble_free_hessian(mesh.vertices, other, true), PhysicsError);
}

}  // namespace
}  // namespace hood_cloth
