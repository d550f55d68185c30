// The Newton reference solver: exact free fall, settling of a pinned cloth with dissipated
// mechanical energy, cloth dropped on a box and a sphere, contact refresh against a body that
// swept over the cloth, hard steps, input validation.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <thread>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/physics/blas_runtime.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/spatial/triangle_bvh.h"
#include "physics_test_util.h"

namespace hood_cloth {
namespace {

using test::grid_mesh;

// A garment stepped by the Newton solver over a static body (or none). Held by pointer: the
// potential refers to the arrays.
struct Sim {
  ClothModel cloth;
  PhysicsParams params;
  std::unique_ptr<IncrementalPotential> potential;
  NewtonSolver solver;
  Points x_prev, x_curr, x_next;
  TriMesh body;
  TriangleBVH bvh;
  bool has_body = false;
  double dt = 1.0 / 30.0;

  NewtonReport step() {
    StepInputs in;
    in.x_prev = &x_prev;
    in.x_curr = &x_curr;
    in.dt = dt;
    if (has_body) {
      in.body.at_t = &body.vertices;
      in.body.at_next = &body.vertices;
      in.body.faces = &body.faces;
      in.body.bvh_at_t = &bvh;
    }
    potential->prepare(in);
    x_next = 2.0 * x_curr - x_prev;
    const NewtonReport report = solver.solve(*potential, in, x_next);
    x_prev.swap(x_curr);
    x_curr.swap(x_next);
    return report;
  }

  // Kinetic energy of the last step's velocity plus the elastic and gravitational energies.
  double mechanical_energy() const {
    const Points v = (x_curr - x_prev) / dt;
    double kinetic = 0.0;
    for (int i = 0; i < v.rows(); ++i) kinetic += 0.5 * cloth.mass[i] * v.row(i).squaredNorm();
    return kinetic + potential->term_value(IncrementalPotential::kStretch, x_curr) +
           potential->term_value(IncrementalPotential::kBend, x_curr) +
           potential->term_value(IncrementalPotential::kGravity, x_curr);
  }

  double max_speed() const { return (x_curr - x_prev).rowwise().norm().maxCoeff() / dt; }
};

std::unique_ptr<Sim> make_sim(const TriMesh& rest, std::vector<int> pinned, double dt) {
  auto s = std::make_unique<Sim>();
  s->cloth = ClothModel::build(rest, Material{}, std::move(pinned), "sim cloth");
  s->potential = std::make_unique<IncrementalPotential>(s->cloth, s->params);
  s->x_prev = rest.vertices;
  s->x_curr = rest.vertices;
  s->dt = dt;
  StepInputs in;
  in.x_prev = &s->x_prev;
  in.x_curr = &s->x_curr;
  in.dt = dt;
  s->potential->prepare(in);  // so that energies can be read before the first step
  return s;
}

void set_body(Sim& s, TriMesh body) {
  s.body = std::move(body);
  s.bvh = TriangleBVH(s.body.vertices, s.body.faces);
  s.has_body = true;
}

TEST(Newton, FreeFallFollowsTheImplicitEulerRecurrence) {
  const TriMesh rest = grid_mesh(4, 4, 0.2, 0.2);
  auto s = make_sim(rest, {}, 1.0 / 30.0);
  const Vec3 v0(0.3, -0.1, 0.5);  // m/s
  for (int i = 0; i < s->x_prev.rows(); ++i) s->x_prev.row(i) -= s->dt * v0.transpose();
  const double g = s->params.gravity;
  for (int step = 0; step < 20; ++step) {
    Points expected = 2.0 * s->x_curr - s->x_prev;
    expected.col(2).array() -= g * s->dt * s->dt;
    const NewtonReport r = s->step();
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r.iterations, 2);
    EXPECT_LE((s->x_curr - expected).cwiseAbs().maxCoeff(), 1e-12) << "step " << step;
  }
  // And the velocity after 20 steps is v0 - g t exactly as in the continuous solution.
  const Vec3 v = (s->x_curr.row(0) - s->x_prev.row(0)).transpose() / s->dt;
  EXPECT_NEAR((v - (v0 - Vec3(0, 0, g * 20 * s->dt))).norm(), 0.0, 1e-10);
}

TEST(Newton, PinnedClothSettlesWithNonIncreasingEnergy) {
  // 10 x 10, 0.5 m, hanging from two corners. dt = 0.1 s: implicit Euler damps the pendulum
  // modes by ~1/sqrt(1 + (w dt)^2) per step, so it comes to rest in the 200 steps.
  const TriMesh rest = grid_mesh(10, 10, 0.5, 0.5);
  auto s = make_sim(rest, {90, 99}, 0.1);
  const double initial = s->mechanical_energy();
  const double scale = s->cloth.mass.sum() * s->params.gravity * 0.5;  // J, m g L
  double energy = initial;
  for (int step = 0; step < 200; ++step) {
    const NewtonReport r = s->step();
    ASSERT_TRUE(r.converged) << "step " << step << " |g| " << r.gradient_norm;
    const double e = s->mechanical_energy();
    // Non-increasing up to the rounding of the energy sum (~1e-16 relative once at rest).
    EXPECT_LE(e, energy + 1e-13 * scale) << "step " << step;
    energy = e;
  }
  EXPECT_LT(energy, initial - 0.1 * scale);  // it fell and dissipated its swing
  EXPECT_LT(s->max_speed(), 1e-4);
  // Static equilibrium: the elastic and gravity forces cancel on every free vertex.
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * s->cloth.num_vertices());
  for (int t : {IncrementalPotential::kStretch, IncrementalPotential::kBend,
                IncrementalPotential::kGravity}) {
    s->potential->term_gradient(t, s->x_curr, g);
  }
  const double weight = s->cloth.mass.maxCoeff() * s->params.gravity;
  for (int v = 0; v < s->cloth.num_vertices(); ++v) {
    if (s->cloth.is_pinned(v)) continue;
    EXPECT_LT(g.segment<3>(3 * v).norm(), 1e-4 * weight) << "vertex " << v;
  }
  // The pins held and the cloth hangs below them.
  EXPECT_EQ(s->x_curr.row(90), rest.vertices.row(90));
  EXPECT_LT(s->x_curr.col(2).minCoeff(), -0.3);
}

// Drops a 10 x 10 cloth (0.5 m) from 2 cm above a body's top and checks that no vertex is ever
// deeper than collision_eps inside it and that it comes to rest on it. "Rest" allows the creep
// of the smoothed friction: below friction_smoothing of slip per step it acts as a viscous
// force, so a cloth pulled sideways by its hanging parts slides at ~1e-4 m/s.
void drop_on(const TriMesh& body, double top) {
  TriMesh rest = grid_mesh(10, 10, 0.5, 0.5);
  rest.vertices.col(2).array() += top + 0.02;
  auto s = make_sim(rest, {}, 1.0 / 30.0);
  set_body(*s, body);
  double deepest = 0.0;
  for (int step = 0; step < 240; ++step) {
    const NewtonReport r = s->step();
    ASSERT_TRUE(r.converged) << "step " << step << " |g| " << r.gradient_norm;
    for (int v = 0; v < s->x_curr.rows(); ++v) {
      deepest = std::min(deepest, test::convex_signed_distance(body, s->x_curr.row(v).transpose()));
    }
  }
  EXPECT_GE(deepest, -s->params.collision_eps);
  EXPECT_LT(s->max_speed(), 2e-3);
  // The centre rests on the body, within collision_eps of its surface (where the penalty
  // carries the weight), and did not fall past it.
  for (int v : {44, 45, 54, 55}) {
    const double d = test::convex_signed_distance(body, s->x_curr.row(v).transpose());
    EXPECT_GT(d, 0.0) << "vertex " << v;
    EXPECT_LT(d, s->params.collision_eps) << "vertex " << v;
  }
  EXPECT_GT(s->x_curr.col(2).maxCoeff(), top - 0.01);
}

TEST(Newton, ClothDroppedOnABoxComesToRestOutsideIt) {
  TriMesh box = make_box(Vec3(0.3, 0.3, 0.2));
  box.vertices.col(2).array() -= 0.1;  // top face at z = 0
  drop_on(box, 0.0);
}

TEST(Newton, ClothDroppedOnASphereComesToRestOutsideIt) {
  TriMesh sphere = make_sphere(0.15, 32);
  sphere.vertices.col(2).array() -= 0.15;  // north pole at z = 0
  drop_on(sphere, 0.0);
}

TEST(Newton, FrictionDragsClothAlongAMovingFloor) {
  // A floor sliding along +x at 0.1 m/s under a resting cloth: friction (the slip is relative to
  // the floor's motion c_{t+1} - c_t) accelerates the cloth to the floor's speed, and the
  // collision term keeps it on top.
  TriMesh rest = grid_mesh(6, 6, 0.3, 0.3);
  rest.vertices.col(2).array() += 1.9e-3;
  auto s = make_sim(rest, {}, 1.0 / 30.0);
  Points floor_t(4, 3), floor_next;
  floor_t << -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0;
  Triangles floor_faces(2, 3);
  floor_faces << 0, 1, 2, 0, 2, 3;
  TriangleBVH bvh(floor_t, floor_faces);
  const double speed = 0.1;
  for (int step = 0; step < 90; ++step) {
    floor_next = floor_t;
    floor_next.col(0).array() += speed * s->dt;
    StepInputs in;
    in.x_prev = &s->x_prev;
    in.x_curr = &s->x_curr;
    in.dt = s->dt;
    in.body = {&floor_t, &floor_next, &floor_faces, &bvh};
    s->potential->prepare(in);
    s->x_next = 2.0 * s->x_curr - s->x_prev;
    ASSERT_TRUE(s->solver.solve(*s->potential, in, s->x_next).converged) << "step " << step;
    s->x_prev.swap(s->x_curr);
    s->x_curr.swap(s->x_next);
    floor_t.swap(floor_next);
    bvh.refit(floor_t);
    EXPECT_GT(s->x_curr.col(2).minCoeff(), 0.0) << "step " << step;
    EXPECT_LT(s->x_curr.col(2).maxCoeff(), s->params.collision_eps) << "step " << step;
  }
  const Eigen::Vector3d v = (s->x_curr - s->x_prev).colwise().mean().transpose() / s->dt;
  EXPECT_NEAR(v.x(), speed, 0.02 * speed);
  EXPECT_NEAR(v.y(), 0.0, 1e-6);
}

// A box sweeps over a cloth within one step, from beyond the contact search radius at t to 4 mm
// over the cloth's plane at t+1; at t each vertex's nearest face is a plate 4.9 cm below, which
// does not hold it against the box. The method's contact set (nearest face at t) leaves the
// cloth inside the box; one round of contact refresh adds the box's bottom face and the
// re-solved step is outside it.
TEST(Newton, ContactRefreshPushesClothOutOfABodyThatSweptOverIt) {
  const TriMesh rest = [] {
    TriMesh m = grid_mesh(4, 4, 0.06, 0.06);
    m.vertices.col(2).array() += 0.049;
    return m;
  }();
  TriMesh box = make_box(Vec3(0.2, 0.2, 0.1));
  TriMesh body;
  body.vertices.resize(4 + box.num_vertices(), 3);
  body.vertices.topRows(4) << -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0;  // the plate, z = 0
  body.faces.resize(2 + box.num_faces(), 3);
  body.faces.topRows(2) << 0, 1, 2, 0, 2, 3;
  body.faces.bottomRows(box.num_faces()) = box.faces.array() + 4;
  Points box_next = box.vertices;
  box_next.col(2).array() += 0.045 + 0.05;  // bottom face at z = 0.045, 4 mm over the cloth
  Points box_t = box_next;
  box_t.col(0).array() += 0.5;  // beyond the search radius at t
  Points body_t = body.vertices, body_next = body.vertices;
  body_t.bottomRows(box.num_vertices()) = box_t;
  body_next.bottomRows(box.num_vertices()) = box_next;
  const TriangleBVH bvh_t(body_t, body.faces), bvh_next(body_next, body.faces);
  TriMesh box_at_next = box;
  box_at_next.vertices = box_next;

  for (int rounds : {0, 2}) {
    auto s = make_sim(rest, {}, 1.0 / 30.0);
    s->params.gravity = 0.0;  // the cloth stays where it is unless a contact moves it
    s->potential = std::make_unique<IncrementalPotential>(s->cloth, s->params);
    s->solver.mutable_options().contact_rounds = rounds;
    StepInputs in;
    in.x_prev = &s->x_prev;
    in.x_curr = &s->x_curr;
    in.dt = s->dt;
    in.body = {&body_t, &body_next, &body.faces, &bvh_t};
    s->potential->prepare(in);
    const size_t contacts_at_t = s->potential->contacts().size();
    EXPECT_EQ(contacts_at_t, 16u);  // every vertex, on the plate
    Points x = s->x_curr;
    const NewtonReport r = solve_with_contact_refresh(s->solver, *s->potential, in, &bvh_next, x);
    ASSERT_TRUE(r.converged);
    double deepest = 1.0;
    for (int v = 0; v < x.rows(); ++v) {
      deepest = std::min(deepest, test::convex_signed_distance(box_at_next, x.row(v).transpose()));
    }
    if (rounds == 0) {
      EXPECT_EQ(r.contact_rounds, 0);
      EXPECT_LT(deepest, -0.0039);  // not moved: 4 mm inside the box
    } else {
      EXPECT_EQ(r.contact_rounds, 1);  // the second round finds nothing to add
      EXPECT_EQ(r.contacts_added, 16);
      EXPECT_EQ(s->potential->contacts().size(), contacts_at_t + 16);
      EXPECT_GT(deepest, 0.0);                      // outside the box ...
      EXPECT_LT(deepest, s->params.collision_eps);  // ... in its penalty layer
      EXPECT_EQ(s->potential->add_contacts_at_next(x, bvh_next), 0);
    }
  }

  // The refresh is checked against the body at t+1 it is given.
  auto s = make_sim(rest, {}, 1.0 / 30.0);
  StepInputs in;
  in.x_prev = &s->x_prev;
  in.x_curr = &s->x_curr;
  in.dt = s->dt;
  in.body = {&body_t, &body_next, &body.faces, &bvh_t};
  IncrementalPotential unprepared(s->cloth, s->params);
  EXPECT_THROW(unprepared.add_contacts_at_next(s->x_curr, bvh_next), PhysicsError);
  IncrementalPotential& p = *s->potential;
  p.prepare(in);
  EXPECT_THROW(p.add_contacts_at_next(s->x_curr, bvh_t), PhysicsError);  // built on body at t
  EXPECT_THROW(p.add_contacts_at_next(s->x_curr.topRows(3), bvh_next), PhysicsError);
  NewtonOptions bad;
  bad.contact_rounds = -1;
  EXPECT_THROW(NewtonSolver{bad}, PhysicsError);
}

TEST(Newton, AllPinnedIsAlreadySolved) {
  const TriMesh rest = grid_mesh(3, 3, 0.1, 0.1);
  auto s = make_sim(rest, {0, 1, 2, 3, 4, 5, 6, 7, 8}, 0.01);
  Points targets = rest.vertices;
  targets.col(2).array() += 0.05;
  StepInputs in;
  in.x_prev = &s->x_prev;
  in.x_curr = &s->x_curr;
  in.pin_targets = &targets;
  in.dt = s->dt;
  s->potential->prepare(in);
  Points x = s->x_curr;
  const NewtonReport r = s->solver.solve(*s->potential, in, x);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(x, targets);
}

TEST(Newton, ConvergesOnAHardStep) {
  // dt = 1/3 s from rest, pinned at two corners, and a bad initial guess: the settling step
  // HOOD's training starts sequences with.
  const TriMesh rest = grid_mesh(10, 10, 0.5, 0.5);
  auto s = make_sim(rest, {90, 99}, 1.0 / 3.0);
  StepInputs in;
  in.x_prev = &s->x_prev;
  in.x_curr = &s->x_curr;
  in.dt = s->dt;
  s->potential->prepare(in);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (const bool noisy : {false, true}) {
    Points x = s->x_curr;
    if (noisy) x = x.unaryExpr([&](double c) { return c + u(rng); });
    const double before = s->potential->value(x);
    const NewtonReport r = s->solver.solve(*s->potential, in, x);
    EXPECT_TRUE(r.converged) << "noisy " << noisy << " |g| " << r.gradient_norm;
    EXPECT_LE(r.gradient_norm,
              std::max(1e-6 * r.initial_gradient_norm, s->solver.options().absolute_tolerance));
    EXPECT_LT(r.energy.total(), before);
    EXPECT_NEAR(r.energy.total(), s->potential->value(x), 1e-12 * std::abs(r.energy.total()));
    EXPECT_GT(r.iterations, 1);
    EXPECT_LT(r.iterations, 50);
    EXPECT_GT(r.seconds, 0.0);
    EXPECT_EQ(x.row(99), s->x_curr.row(99));
  }
  // A tolerance floor stops the solve once the gradient is under it, and earlier than without.
  Points x = s->x_curr;
  const NewtonReport full = s->solver.solve(*s->potential, in, x);
  x = s->x_curr;
  const double floor = 1e-2 * full.initial_gradient_norm;
  const NewtonReport loose = s->solver.solve(*s->potential, in, x, floor);
  EXPECT_TRUE(loose.converged);
  EXPECT_LE(loose.gradient_norm, floor);
  EXPECT_LT(loose.iterations, full.iterations);
  x = s->x_curr;
  EXPECT_EQ(s->solver.solve(*s->potential, in, x, 2 * full.initial_gradient_norm).iterations, 0);
}

TEST(Newton, RejectsBadInputs) {
  EXPECT_THROW(NewtonSolver(NewtonOptions{0}), PhysicsError);
  NewtonOptions bad;
  bad.armijo = 1.0;
  EXPECT_THROW(NewtonSolver{bad}, PhysicsError);

  const TriMesh rest = grid_mesh(3, 3, 0.1, 0.1);
  auto s = make_sim(rest, {0}, 0.01);
  StepInputs in;
  in.x_prev = &s->x_prev;
  in.x_curr = &s->x_curr;
  in.dt = s->dt;
  Points x = s->x_curr;
  const IncrementalPotential unprepared(s->cloth, s->params);
  EXPECT_THROW(s->solver.solve(unprepared, in, x), PhysicsError);
  s->potential->prepare(in);
  StepInputs other = in;
  other.dt = 0.02;
  EXPECT_THROW(s->solver.solve(*s->potential, other, x), PhysicsError);
  Points short_x = x.topRows(4);
  EXPECT_THROW(s->solver.solve(*s->potential, in, short_x), PhysicsError);
  EXPECT_THROW(s->solver.solve(*s->potential, in, x, -1.0), PhysicsError);
  EXPECT_THROW(s->solver.solve(*s->potential, in, x, std::nan("")), PhysicsError);
  x(3, 1) = std::nan("");
  EXPECT_THROW(s->solver.solve(*s->potential, in, x), PhysicsError);
  s->solver.mutable_options().max_iterations = 0;
  x = s->x_curr;
  EXPECT_THROW(s->solver.solve(*s->potential, in, x), PhysicsError);
}

TEST(Newton, OneSolverServesGarmentsInTurn) {
  // The cached pattern follows the cloth it is given.
  auto a = make_sim(grid_mesh(3, 3, 0.1, 0.1), {0}, 0.05);
  auto b = make_sim(grid_mesh(4, 5, 0.1, 0.2), {}, 0.05);
  NewtonSolver solver;
  for (int k = 0; k < 2; ++k) {
    for (Sim* s : {a.get(), b.get()}) {
      StepInputs in;
      in.x_prev = &s->x_prev;
      in.x_curr = &s->x_curr;
      in.dt = s->dt;
      s->potential->prepare(in);
      Points x = s->x_curr;
      EXPECT_TRUE(solver.solve(*s->potential, in, x).converged);
    }
  }
}

// CHOLMOD's OpenMP team would start threads beside the solver's (blas_runtime.h,
// SerialOpenMPScope.CholmodFactorizesInsideItOnTheCallingThreadAlone shows it does without the
// scope); the solver factorizes on its own thread. Counted on a fresh thread, before it ends.
TEST(Newton, FactorizesWithoutStartingThreads) {
  set_blas_threads(1);
  const TriMesh rest = grid_mesh(20, 20, 0.4, 0.4);
  auto s = make_sim(rest, {380, 399}, 1.0 / 30.0);
  int started = -1, levels_before = -2, levels_after = -3;
  NewtonReport report;
  std::thread([&] {
    levels_before = openmp_max_active_levels();
    const int before = test::process_threads();
    report = s->step();
    started = test::process_threads() - before;
    levels_after = openmp_max_active_levels();
  }).join();
  EXPECT_GT(report.factorizations, 0);
  EXPECT_EQ(started, 0);
  EXPECT_EQ(levels_after, levels_before);  // the thread's OpenMP setting is restored
}

}  // namespace
}  // namespace hood_cloth
