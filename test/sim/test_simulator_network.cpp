// The network solver of the simulator: a scene with `solver: {type: network, weights: ...}` on a
// small random model (test/common/random_model.h; no trained model needed) steps without NaN,
// gives exactly what InferenceEngine::predict gives on the same inputs, and reports the
// potential at its prediction; bad weights fail at load naming the file and key.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <new>
#include <sstream>

#include "../common/count_allocations.h"
#include "../common/grid_mesh.h"
#include "../common/random_model.h"
#include "../common/temp_dir.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/model/engine.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

using testing::TempDir;

// An nx x ny grid (spacing h, m) at height z0 as OBJ text, counter-clockwise seen from +z.
std::string grid_obj(int nx, int ny, double h, double z0) {
  std::ostringstream obj;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) obj << "v " << i * h << " " << j * h << " " << z0 << "\n";
  }
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i + 1, b = a + 1, c = a + nx, d = c + 1;  // 1-based
      obj << "f " << a << " " << b << " " << d << "\nf " << a << " " << d << " " << c << "\n";
    }
  }
  return obj.str();
}

// Two garments (a 9 x 9 cloth 1 cm above a body patch, pinned at a corner to the frame `hand`,
// and a 6 x 4 strip away from the body, pinned to nothing) with the network solver.
struct NetworkScene {
  TempDir dir;
  std::string weights, scene;
  explicit NetworkScene(const std::string& solver_extra = "") {
    dir.write("cloth.obj", grid_obj(9, 9, 0.02, 0.012));
    dir.write("strip.obj", grid_obj(6, 4, 0.03, 0.5));
    weights = dir.file("model.safetensors");
    save_model(testing::random_model(testing::small_network_config()), weights);
    scene = dir.write("scene.yaml",
                      "name: net\n"
                      "dt: 0.0333333333333333\n"
                      "frames:\n  - {name: hand, rest_pose: {xyz: [0, 0, 0.012]}}\n"
                      "garments:\n"
                      "  - name: cloth\n    mesh: cloth.obj\n"
                      "    pins: [{name: corner, frame: hand, vertices: [0]}]\n"
                      "  - name: strip\n    mesh: strip.obj\n"
                      "    material: {area_density: 0.3, bending: 1.0e-6}\n"
                      "solver: {type: network, weights: model.safetensors" +
                          solver_extra +
                          "}\n"
                          // The random network's steps are garbage the guard would replace.
                          "fallback: {enabled: false}\n");
  }
};

// The scene's model with a body patch under the cloth (a body-less scene given a body mesh).
SceneModel model_with_body(const SceneConfig& config) {
  SceneModel model = SceneModel::build(config);
  const TriMesh body = testing::grid_mesh(4, 7, 0.03);
  model.body_faces = body.faces;
  model.body_rest = body.vertices;
  return model;
}

// Body frame k: the patch sliding along x and sinking a little, the hand moving up.
BodyFrame frame_at(const SceneModel& model, int k) {
  BodyFrame f = rest_frame(model);
  f.time = k * model.config.dt;
  f.body.col(0).array() += 0.001 * k;
  f.body.col(2).array() -= 0.0005 * k;
  f.frames.back().translation() += Vec3(0.0, 0.0, 0.002 * k);
  return f;
}

// Steps 1 - 3 of three variants of one scene side by side, each from the same state: the first
// variant's before step 1, the second's after each step. `check(k, before, a, b, c)` sees the
// state before step k and the three after it.
template <class Check>
void step_three_variants(const SceneModel& first, const SceneModel& second, const SceneModel& third,
                         Check check) {
  Simulator a(first), b(second), c(third);
  SceneState sa;
  a.reset(sa);
  for (int k = 1; k <= 3; ++k) {
    SceneState sb = sa, sc = sa;
    const SceneState before = sa;
    a.step(sa, frame_at(first, k));
    b.step(sb, frame_at(second, k));
    c.step(sc, frame_at(third, k));
    check(k, before, sa, sb, sc);
    sa = sb;  // all go on from the second variant's state
  }
}

// A 0.3 x 0.3 x 0.1 m box over the 9 x 9 cloth from z = -0.006 up, so that the cloth (at 0.012,
// falling some 11 mm in the first step) is inside it: the case of a body part sweeping into the
// cloth within one step.
TriMesh box_over_cloth() {
  TriMesh box = make_box(Vec3(0.3, 0.3, 0.1));
  box.vertices.col(0).array() += 0.08;
  box.vertices.col(1).array() += 0.08;
  box.vertices.col(2).array() += -0.006 + 0.05;
  return box;
}

std::string scene_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const SceneError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no SceneError";
  return "";
}

TEST(NetworkSolver, LoadsTheModelAndBuildsAGraphPerGarment) {
  const NetworkScene s(", threads: 1");
  const SceneConfig config = SceneConfig::load(s.scene);
  EXPECT_EQ(config.solver, "network");
  EXPECT_EQ(config.network.weights, s.weights);  // resolved against the scene's folder
  EXPECT_EQ(config.network.threads, 1);
  const SceneModel model = SceneModel::build(config);
  ASSERT_TRUE(model.network);
  EXPECT_EQ(model.network->config.latent_size, 16);
  ASSERT_EQ(model.garments.size(), 2u);
  for (const auto& g : model.garments) {
    EXPECT_EQ(g.graph.num_vertices(), g.cloth.num_vertices());
    EXPECT_EQ(g.graph.hierarchy.num_levels(), model.network->config.num_levels());
    EXPECT_EQ(g.graph.pinned, g.cloth.pinned);
    EXPECT_EQ(g.graph.name, g.name);
  }
  EXPECT_EQ(model.garments[0].graph.pinned.size(), 1u);
  EXPECT_TRUE(model.garments[1].graph.pinned.empty());
  // The Newton solver reads no model.
  SceneConfig newton = config;
  newton.solver = "newton";
  EXPECT_FALSE(SceneModel::build(newton).network);
}

TEST(NetworkSolver, StepsWithoutNaN) {
  const NetworkScene s;
  const SceneModel model = model_with_body(SceneConfig::load(s.scene));
  Simulator sim(model);
  ASSERT_NE(sim.engine(), nullptr);
  SceneState state;
  sim.reset(state);
  constexpr int kSteps = 30;
  for (int k = 1; k <= kSteps; ++k) {
    sim.step(state, frame_at(model, k));
    // At first the cloth lies within 3 cm of the body: body edges take part.
    if (k == 1) {
      EXPECT_FALSE(sim.engine()->stats().body_skipped);
    }
    for (size_t g = 0; g < model.garments.size(); ++g) {
      const auto& r = state.last_reports[g];
      ASSERT_TRUE(r.finite) << model.garments[g].name << " step " << k;
      ASSERT_TRUE(state.x_curr[g].allFinite());
      EXPECT_TRUE(std::isfinite(r.newton.energy.total()));
      EXPECT_NE(r.newton.energy.gravity, 0.0);
      EXPECT_TRUE(std::isfinite(r.newton.gradient_norm));
      EXPECT_GT(r.newton.gradient_norm, 0.0);
      EXPECT_TRUE(r.newton.converged);
      EXPECT_EQ(r.newton.iterations, 0);
      EXPECT_GE(r.newton.seconds, 0.0);
    }
  }
  EXPECT_EQ(state.frame, kSteps);
  EXPECT_NEAR(state.time, kSteps * model.config.dt, 1e-9);
  EXPECT_EQ(sim.engine()->stats().steps, kSteps);
  // The garments moved (the random network predicts non-zero accelerations).
  EXPECT_GT((state.x_curr[1] - model.garments[1].cloth.rest).cwiseAbs().maxCoeff(), 1e-6);
}

// solver.report_energy: false skips the potential at the prediction: the same steps, bit for
// bit, with the energy and gradient left out of the report.
TEST(NetworkSolver, WithoutTheEnergyReportTheStepsAreTheSame) {
  const NetworkScene s(", report_energy: false");
  const SceneConfig quiet = SceneConfig::load(s.scene);
  EXPECT_FALSE(quiet.network.report_energy);
  SceneConfig full = quiet;
  full.network.report_energy = true;
  const SceneModel quiet_model = model_with_body(quiet), full_model = model_with_body(full);
  Simulator a(full_model), b(quiet_model);
  SceneState sa, sb;
  a.reset(sa);
  b.reset(sb);
  for (int k = 1; k <= 10; ++k) {
    a.step(sa, frame_at(full_model, k));
    b.step(sb, frame_at(quiet_model, k));
    for (size_t g = 0; g < full_model.garments.size(); ++g) {
      ASSERT_EQ(sa.x_curr[g], sb.x_curr[g]) << "garment " << g << " step " << k;
      const GarmentStepReport &ra = sa.last_reports[g], &rb = sb.last_reports[g];
      EXPECT_TRUE(ra.energy_reported);
      EXPECT_GT(ra.newton.gradient_norm, 0.0);
      EXPECT_FALSE(rb.energy_reported);
      EXPECT_EQ(rb.newton.gradient_norm, 0.0);
      EXPECT_EQ(ra.max_edge_strain, rb.max_edge_strain);
      EXPECT_EQ(ra.max_penetration, rb.max_penetration);
    }
  }
}

// solver.precision: bfloat16 runs the engine on its BF16 kernels where the CPU has them
// (float32 elsewhere): steps within the kernels' bound of the float32 steps.
TEST(NetworkSolver, Bfloat16PrecisionStaysNearTheFloat32Steps) {
  const NetworkScene s(", precision: bfloat16");
  const SceneConfig rounded = SceneConfig::load(s.scene);
  EXPECT_EQ(rounded.network.precision, "bfloat16");
  SceneConfig exact = rounded;
  exact.network.precision = "float32";
  const SceneModel rounded_model = model_with_body(rounded), exact_model = model_with_body(exact);
  Simulator a(exact_model), b(rounded_model);
  EXPECT_FALSE(a.engine()->stats().bf16);
  EXPECT_EQ(b.engine()->stats().bf16, InferenceEngine::bf16_available());
  SceneState sa, sb;
  a.reset(sa);
  b.reset(sb);
  for (int k = 1; k <= 3; ++k) {
    // Each step from the same state: one step's rounding, not a rollout's divergence.
    sb = sa;
    a.step(sa, frame_at(exact_model, k));
    b.step(sb, frame_at(rounded_model, k));
    for (size_t g = 0; g < exact_model.garments.size(); ++g) {
      const Points step = sa.x_curr[g] - sb.x_prev[g];
      const double moved = step.cwiseAbs().maxCoeff();
      ASSERT_GT(moved, 0.0);
      EXPECT_LT((sa.x_curr[g] - sb.x_curr[g]).cwiseAbs().maxCoeff(), 2e-2 * moved + 1e-7)
          << "garment " << g << " step " << k;
    }
  }
}

// solver.refine_iterations: Newton iterations from the network's step on the same potential.
// From the same state, one iteration never raises the energy of the network's step (line
// search) and is reported as such; fifty reach the energy of Newton's own step (the positions
// can differ by a millimetre along the nearly flat directions of a cloth lying on the body).
TEST(NetworkSolver, RefineIterationsTakeTheStepToNewtonsMinimum) {
  const NetworkScene s(", refine_iterations: 1");
  const SceneConfig once = SceneConfig::load(s.scene);
  EXPECT_EQ(once.network.refine_iterations, 1);
  SceneConfig plain = once, fifty = once, newton = once;
  plain.network.refine_iterations = 0;
  fifty.network.refine_iterations = 50;
  newton.solver = "newton";
  newton.newton.contact_rounds = 0;  // the refinement keeps the contacts at t too
  // Both to a tight tolerance: relative to the initial gradient, which differs between a start
  // at the random network's step and one at coasting.
  for (SceneConfig* c : {&fifty, &newton}) c->newton.relative_tolerance = 1e-12;
  const SceneModel plain_model = model_with_body(plain), once_model = model_with_body(once),
                   fifty_model = model_with_body(fifty), newton_model = model_with_body(newton);
  Simulator a(plain_model), b(once_model), c(fifty_model), n(newton_model);
  SceneState sa;
  a.reset(sa);
  for (int k = 1; k <= 3; ++k) {
    SceneState sb = sa, sc = sa, sn = sa;  // each step from the same state
    a.step(sa, frame_at(plain_model, k));
    b.step(sb, frame_at(once_model, k));
    c.step(sc, frame_at(fifty_model, k));
    n.step(sn, frame_at(newton_model, k));
    for (size_t g = 0; g < plain_model.garments.size(); ++g) {
      const NewtonReport &ra = sa.last_reports[g].newton, &rb = sb.last_reports[g].newton,
                         &rc = sc.last_reports[g].newton, &rn = sn.last_reports[g].newton;
      const double scale = 1e-9 * (1.0 + std::abs(ra.energy.total()));
      EXPECT_EQ(ra.iterations, 0);
      EXPECT_EQ(rb.iterations, 1) << "garment " << g << " step " << k;
      EXPECT_TRUE(sb.last_reports[g].energy_reported);
      EXPECT_TRUE(rb.converged);  // it stops at its count by design
      EXPECT_LE(rb.energy.total(), ra.energy.total() + scale) << "garment " << g << " step " << k;
      EXPECT_LE(rc.energy.total(), rb.energy.total() + scale) << "garment " << g << " step " << k;
      EXPECT_LT(rb.energy.total(), ra.energy.total()) << "garment " << g << " step " << k;
      EXPECT_NEAR(rc.energy.total(), rn.energy.total(), 1e-6 * (1.0 + std::abs(rn.energy.total())))
          << "garment " << g << " step " << k;
    }
  }
  const NetworkScene bad(", refine_iterations: -1");
  const std::string e = scene_error([&] { SceneConfig::load(bad.scene); });
  EXPECT_NE(e.find("solver.refine_iterations"), std::string::npos) << e;
  EXPECT_NE(e.find("is not in [0, 100]"), std::string::npos) << e;
}

// solver.line_search: the network's step moved along the segment from coasting. From the same
// state it lies on that segment and its energy is at most the plain step's (the random
// network's steps are far from the minimum, so strictly below).
TEST(NetworkSolver, LineSearchMovesTheStepAlongTheSegmentFromCoasting) {
  const NetworkScene s(", line_search: true");
  const SceneConfig searched = SceneConfig::load(s.scene);
  EXPECT_TRUE(searched.network.line_search);
  SceneConfig plain = searched, refined = searched;
  plain.network.line_search = false;
  refined.network.refine_iterations = 1;  // then a Newton iteration from the searched step
  const SceneModel plain_model = model_with_body(plain), searched_model = model_with_body(searched),
                   refined_model = model_with_body(refined);
  step_three_variants(
      plain_model, searched_model, refined_model,
      [&](int k, const SceneState& before, const SceneState& sa, const SceneState& sb,
          const SceneState& sc) {
        for (size_t g = 0; g < plain_model.garments.size(); ++g) {
          const double ea = sa.last_reports[g].newton.energy.total(),
                       eb = sb.last_reports[g].newton.energy.total(),
                       ec = sc.last_reports[g].newton.energy.total();
          EXPECT_LT(eb, ea) << "garment " << g << " step " << k;
          EXPECT_LE(ec, eb + 1e-9 * (1.0 + std::abs(eb))) << "garment " << g << " step " << k;
          EXPECT_EQ(sc.last_reports[g].newton.iterations, 1);
          // x_b = coasting + alpha (x_a - coasting) for one alpha in [0, 2].
          const Points coasting = 2.0 * before.x_curr[g] - before.x_prev[g];
          const Points d = sa.x_curr[g] - coasting;
          const Eigen::Index v = [&] {
            Eigen::Index i;
            d.rowwise().norm().maxCoeff(&i);
            return i;
          }();
          const double alpha =
              (sb.x_curr[g] - coasting).row(v).dot(d.row(v)) / d.row(v).squaredNorm();
          EXPECT_GE(alpha, 0.0);
          EXPECT_LE(alpha, 2.0);
          for (int u = 0; u < d.rows(); ++u) {
            if (std::count(plain_model.garments[g].cloth.pinned.begin(),
                           plain_model.garments[g].cloth.pinned.end(), u) > 0) {
              continue;  // at the pin target in both
            }
            EXPECT_LE((sb.x_curr[g].row(u) - coasting.row(u) - alpha * d.row(u)).norm(), 1e-12)
                << "garment " << g << " step " << k << " vertex " << u;
          }
        }
      });
  const NetworkScene bad(", line_search: maybe");
  const std::string e = scene_error([&] { SceneConfig::load(bad.scene); });
  EXPECT_NE(e.find("solver.line_search"), std::string::npos) << e;
}

// solver.smoothing_iterations: Jacobi-PCG iterations from the (line-searched) step. From the
// same state the smoothed step's energy is below the searched one's, and more iterations go
// lower; the time is counted in the step's seconds.
TEST(NetworkSolver, SmoothingIterationsLowerTheSearchedStepsEnergy) {
  const NetworkScene s(", line_search: true, smoothing_iterations: 3");
  const SceneConfig three = SceneConfig::load(s.scene);
  EXPECT_EQ(three.network.smoothing_iterations, 3);
  EXPECT_EQ(three.network.describe_step_corrections(),
            "line search from coasting, 3 Jacobi-PCG smoothing iteration(s)");
  SceneConfig searched = three, ten = three;
  searched.network.smoothing_iterations = 0;
  ten.network.smoothing_iterations = 10;
  const SceneModel searched_model = model_with_body(searched), three_model = model_with_body(three),
                   ten_model = model_with_body(ten);
  step_three_variants(searched_model, three_model, ten_model,
                      [&](int k, const SceneState&, const SceneState& sa, const SceneState& sb,
                          const SceneState& sc) {
                        for (size_t g = 0; g < searched_model.garments.size(); ++g) {
                          const double ea = sa.last_reports[g].newton.energy.total(),
                                       eb = sb.last_reports[g].newton.energy.total(),
                                       ec = sc.last_reports[g].newton.energy.total();
                          EXPECT_LT(eb, ea) << "garment " << g << " step " << k;
                          EXPECT_LE(ec, eb) << "garment " << g << " step " << k;
                          EXPECT_GT(sb.last_reports[g].newton.seconds, 0.0);
                          for (int v : searched_model.garments[g].cloth.pinned) {
                            EXPECT_EQ(sb.x_curr[g].row(v), sa.x_curr[g].row(v)) << "pin " << v;
                          }
                        }
                      });
  const NetworkScene bad(", smoothing_iterations: 101");
  const std::string e = scene_error([&] { SceneConfig::load(bad.scene); });
  EXPECT_NE(e.find("solver.smoothing_iterations"), std::string::npos) << e;
  EXPECT_NE(e.find("is not in [0, 100]"), std::string::npos) << e;
}

// solver.refine_contact_rounds: a box that was far from the cloth at t is over it at t+1, its
// bottom face below the cloth (the case of a body part sweeping into the cloth within one
// step). The refined step holds the contacts of t (none with the box) and leaves the cloth inside
// it; with the refresh the free vertices are pushed out through the bottom face.
TEST(NetworkSolver, RefineContactRoundsPushTheRefinedStepOutOfTheBody) {
  for (int rounds : {0, 6}) {
    const NetworkScene s(fmt::format(", refine_iterations: 20, refine_contact_rounds: {}", rounds));
    const SceneConfig config = SceneConfig::load(s.scene);
    EXPECT_EQ(config.network.refine_contact_rounds, rounds);
    SceneModel model = SceneModel::build(config);
    const TriMesh box = box_over_cloth();
    model.body_faces = box.faces;
    model.body_rest = box.vertices;
    model.body_rest.col(0).array() += 0.5;  // at t, beyond the contact search radius
    Simulator sim(model);
    SceneState state;
    sim.reset(state);
    BodyFrame next = rest_frame(model);
    next.time = model.config.dt;
    next.body = box.vertices;
    sim.step(state, next);
    const GarmentStepReport& r = state.last_reports[0];  // the cloth
    ASSERT_TRUE(r.finite);
    EXPECT_GT(r.newton.iterations, 0);
    if (rounds == 0) {
      EXPECT_EQ(r.newton.contacts_added, 0);
      EXPECT_GT(r.max_free_penetration, 3e-3);  // left inside
    } else {
      EXPECT_GT(r.newton.contacts_added, 0);
      EXPECT_GE(r.newton.contact_rounds, 1);
      EXPECT_LT(r.max_free_penetration, 1e-4);  // out, through the bottom face
    }
  }
  const NetworkScene bad(", refine_iterations: 1, refine_contact_rounds: 101");
  const std::string e = scene_error([&] { SceneConfig::load(bad.scene); });
  EXPECT_NE(e.find("solver.refine_contact_rounds"), std::string::npos) << e;
  EXPECT_NE(e.find("is not in [0, 100]"), std::string::npos) << e;
}

// solver.lift_out_of_body: the box of the test above sweeps over the cloth within one step. The
// plain network leaves free vertices inside it; with the lift every free vertex the step left
// inside is moved out along its nearest face's normal to collision_eps outside (through the
// bottom face here), and the others are the plain step's to the bit.
TEST(NetworkSolver, LiftOutOfBodyMovesTheFreeVerticesInsideOut) {
  const NetworkScene s(", lift_out_of_body: true");
  const SceneConfig lifted_config = SceneConfig::load(s.scene);
  EXPECT_TRUE(lifted_config.network.lift_out_of_body);
  SceneConfig plain_config = lifted_config;
  plain_config.network.lift_out_of_body = false;
  const TriMesh box = box_over_cloth();
  const auto with_box = [&](const SceneConfig& config) {
    SceneModel model = SceneModel::build(config);
    model.body_faces = box.faces;
    model.body_rest = box.vertices;
    model.body_rest.col(0).array() += 0.5;  // at t, beyond the contact search radius
    return model;
  };
  const SceneModel plain_model = with_box(plain_config), lifted_model = with_box(lifted_config);
  Simulator plain(plain_model), lifted(lifted_model);
  SceneState a, b;
  plain.reset(a);
  lifted.reset(b);
  BodyFrame next = rest_frame(plain_model);
  next.time = plain_model.config.dt;
  next.body = box.vertices;
  plain.step(a, next);
  lifted.step(b, next);
  const GarmentStepReport &ra = a.last_reports[0], &rb = b.last_reports[0];  // the cloth
  ASSERT_TRUE(ra.finite);
  ASSERT_TRUE(rb.finite);
  EXPECT_EQ(ra.free_lifted, 0);
  EXPECT_GT(ra.max_free_penetration, 3e-3);  // left inside
  EXPECT_GT(rb.free_lifted, 0);
  EXPECT_GT(rb.max_free_lift, 3e-3);
  EXPECT_EQ(rb.max_free_penetration, 0.0);  // every free vertex out
  const TriangleBVH body(box.vertices, box.faces);
  const GarmentModel& cloth = lifted_model.garments[0];
  const double eps = lifted_model.config.physics.collision_eps;
  int moved = 0;
  for (int v = 0; v < cloth.cloth.num_vertices(); ++v) {
    const Vec3 p = b.x_curr[0].row(v).transpose();
    if (b.x_curr[0].row(v) == a.x_curr[0].row(v)) continue;
    ++moved;
    EXPECT_FALSE(cloth.cloth.is_pinned(v)) << v;
    const NearestFace nf = body.nearest(p, 0.05);
    ASSERT_GE(nf.face, 0) << v;
    EXPECT_NEAR(body.face_normal(nf.face).dot(p - nf.point), eps, 1e-9) << v;
    EXPECT_NEAR(p.z(), -0.006 - eps, 1e-9) << v;  // out through the bottom face
  }
  EXPECT_EQ(moved, rb.free_lifted);
  // The strip, far from the box, is the plain step's.
  EXPECT_EQ(b.x_curr[1], a.x_curr[1]);
  EXPECT_EQ(b.last_reports[1].free_lifted, 0);
  const NetworkScene bad(", lift_out_of_body: maybe");
  const std::string e = scene_error([&] { SceneConfig::load(bad.scene); });
  EXPECT_NE(e.find("solver.lift_out_of_body"), std::string::npos) << e;
}

// solver.strain_limit: the random network's steps stretch edges far beyond 20%; limited, no edge
// of a published step is longer than 1.2 times its rest length, and the report says how far the
// step itself went.
TEST(NetworkSolver, StrainLimitBoundsThePublishedStretch) {
  const NetworkScene s(", strain_limit: 0.2, strain_limit_iterations: 200");
  const SceneConfig limited_config = SceneConfig::load(s.scene);
  EXPECT_DOUBLE_EQ(limited_config.network.strain_limit, 0.2);
  EXPECT_EQ(limited_config.network.strain_limit_iterations, 200);
  SceneConfig plain_config = limited_config;
  plain_config.network.strain_limit = 0;
  const SceneModel plain_model = model_with_body(plain_config),
                   limited_model = model_with_body(limited_config);
  Simulator plain(plain_model), limited(limited_model);
  SceneState a, b;
  plain.reset(a);
  limited.reset(b);
  double plain_worst = 0;
  for (int k = 1; k <= 5; ++k) {
    plain.step(a, frame_at(plain_model, k));
    limited.step(b, frame_at(limited_model, k));
    for (size_t g = 0; g < limited_model.garments.size(); ++g) {
      const GarmentStepReport& r = b.last_reports[g];
      ASSERT_TRUE(r.finite);
      EXPECT_LE(r.max_edge_stretch, 0.2 + 1e-4) << "garment " << g << " step " << k;
      if (r.strain_limited_edges > 0) {
        EXPECT_GT(r.stretch_before_limit, 0.2);
      }
      EXPECT_EQ(a.last_reports[g].strain_limited_edges, 0);
      plain_worst = std::max(plain_worst, a.last_reports[g].max_edge_stretch);
    }
  }
  EXPECT_GT(plain_worst, 0.2);  // the limit had work to do
  for (const auto& [extra, key] : std::vector<std::pair<std::string, std::string>>{
           {", strain_limit: -0.1", "solver.strain_limit"},
           {", strain_limit: .nan", "solver.strain_limit"},
           {", strain_limit_iterations: 0", "solver.strain_limit_iterations"}}) {
    const NetworkScene bad(extra);
    const std::string e = scene_error([&] { SceneConfig::load(bad.scene); });
    EXPECT_NE(e.find(key), std::string::npos) << e;
  }
}

TEST(NetworkSolver, MatchesTheEngineOnTheSameInputsExactly) {
  const NetworkScene s;
  const SceneModel model = model_with_body(SceneConfig::load(s.scene));
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  constexpr int kSteps = 3;  // the cloth still near the body: body edges in the batch
  SceneState before;
  for (int k = 1; k <= kSteps; ++k) {
    before = state;
    sim.step(state, frame_at(model, k));
  }
  EXPECT_FALSE(sim.engine()->stats().body_skipped);
  EXPECT_GT(sim.engine()->stats().edges_updated, 0);

  // The last step again, by hand: the same inputs to a fresh engine on the same model.
  const BodyFrame next = frame_at(model, kSteps);
  const BodyFrame prev = frame_at(model, kSteps - 2);
  std::vector<Points> targets(model.garments.size());
  std::vector<GarmentStepInput> inputs(model.garments.size());
  const Points normals = vertex_normals(before.body.body, model.body_faces);
  const PointGrid grid(before.body.body, model.network->config.body_edge_radius);
  for (size_t g = 0; g < model.garments.size(); ++g) {
    const auto& garment = model.garments[g];
    targets[g] = before.x_curr[g];
    for (const auto& pin : garment.pins) {
      for (size_t i = 0; i < pin.vertices.size(); ++i) {
        targets[g].row(pin.vertices[i]) =
            (next.frames[static_cast<size_t>(pin.frame)] *
             Vec3(pin.local.row(static_cast<Eigen::Index>(i)).transpose()))
                .transpose();
      }
    }
    GarmentStepInput& in = inputs[g];
    in.graph = &garment.graph;
    in.x_prev = &before.x_prev[g];
    in.x_curr = &before.x_curr[g];
    in.pin_targets = &targets[g];
    in.mass = &garment.cloth.mass;  // lumped masses, as the physics uses
    in.material = garment.cloth.material;
    in.dt = model.config.dt;
    in.body_prev = &prev.body;
    in.body_curr = &before.body.body;
    in.body_next = &next.body;
    in.body_normals = &normals;
    in.body_grid = &grid;
  }
  EXPECT_EQ(before.body_prev, prev.body);
  InferenceEngine engine(*model.network);
  std::vector<Points> expected;
  engine.predict(inputs, &expected);
  ASSERT_EQ(expected.size(), model.garments.size());
  for (size_t g = 0; g < model.garments.size(); ++g) {
    EXPECT_EQ(state.x_curr[g], expected[g]) << model.garments[g].name;
    EXPECT_EQ(state.x_prev[g], before.x_curr[g]);
  }
  // Pinned vertices are at their targets (to float precision: the engine runs in float32).
  EXPECT_LT((state.x_curr[0].row(0) - targets[0].row(0)).norm(), 1e-6);
  // The reported energy is the potential at the prediction.
  IncrementalPotential potential(model.garments[0].cloth, model.config.physics);
  TriangleBVH bvh(before.body.body, model.body_faces);
  StepInputs si;
  si.x_prev = &before.x_prev[0];
  si.x_curr = &before.x_curr[0];
  si.pin_targets = &targets[0];
  si.dt = model.config.dt;
  si.body.at_t = &before.body.body;
  si.body.at_next = &next.body;
  si.body.faces = &model.body_faces;
  si.body.bvh_at_t = &bvh;
  potential.prepare(si);
  EXPECT_NEAR(state.last_reports[0].newton.energy.total(), potential.value(state.x_curr[0]),
              1e-7 * (1.0 + std::abs(potential.value(state.x_curr[0]))));
}

TEST(NetworkSolver, AStepAllocatesNothingAfterTheFirstFrames) {
  for (const std::string extra : {"", ", lift_out_of_body: true, strain_limit: 0.2",
                                  ", line_search: true, smoothing_iterations: 3"}) {
    const NetworkScene s(extra);
    const SceneModel model = model_with_body(SceneConfig::load(s.scene));
    Simulator sim(model);
    SceneState state;
    sim.reset(state);
    std::vector<BodyFrame> frames;
    for (int k = 1; k <= 8; ++k) frames.push_back(frame_at(model, k));
    for (int k = 0; k < 3; ++k) sim.step(state, frames[static_cast<size_t>(k)]);
    const std::int64_t before = testing::allocations.load();
    for (int k = 3; k < 8; ++k) sim.step(state, frames[static_cast<size_t>(k)]);
    EXPECT_EQ(testing::allocations.load() - before, 0)
        << "heap allocations in 5 network steps" << extra;
    EXPECT_TRUE(state.x_curr[0].allFinite());
  }
}

TEST(NetworkSolver, RunsWithoutABodyAndMatchesNewtonsReportLayout) {
  const NetworkScene s;
  const SceneModel model = SceneModel::build(SceneConfig::load(s.scene));  // no body
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  for (int k = 1; k <= 5; ++k) {
    BodyFrame f = rest_frame(model);
    f.time = k * model.config.dt;
    sim.step(state, f);
  }
  EXPECT_TRUE(sim.engine()->stats().body_skipped);
  for (size_t g = 0; g < model.garments.size(); ++g) {
    EXPECT_TRUE(state.last_reports[g].finite);
    EXPECT_EQ(state.last_reports[g].max_penetration, 0.0);
    EXPECT_TRUE(state.x_curr[g].allFinite());
  }
  EXPECT_NEAR(state.time, 5 * model.config.dt, 1e-12);
}

TEST(NetworkSolver, GraphFollowsPinEdits) {
  const NetworkScene s;
  SceneModel model = SceneModel::build(SceneConfig::load(s.scene));
  auto& strip = model.garments[1];
  strip.cloth = ClothModel::build(TriMesh{strip.cloth.rest, strip.cloth.faces},
                                  strip.cloth.material, {2, 5}, strip.name);
  build_garment_graph(model, 1);
  EXPECT_EQ(strip.graph.pinned, (std::vector<int>{2, 5}));
  EXPECT_EQ(strip.graph.node_type[2], kNodePinned);
  EXPECT_THROW(build_garment_graph(model, 2), Error);
}

TEST(NetworkSolver, WeightsErrorsNameTheFileAndKey) {
  // No weights at all.
  {
    const NetworkScene s;
    const std::string scene = s.dir.write(
        "bare.yaml", "garments:\n  - {name: g, mesh: strip.obj}\nsolver: {type: network}\n");
    const std::string e = scene_error([&] { SceneConfig::load(scene); });
    EXPECT_NE(e.find("bare.yaml: solver.weights"), std::string::npos) << e;
    EXPECT_NE(e.find("needs 'weights'"), std::string::npos) << e;
  }
  // A weights file that does not exist.
  {
    const NetworkScene s;
    const std::string scene =
        s.dir.write("missing.yaml",
                    "garments:\n  - {name: g, mesh: strip.obj}\n"
                    "solver: {type: network, weights: no_such_model.safetensors}\n");
    const std::string e = scene_error([&] { SceneConfig::load(scene); });
    EXPECT_NE(e.find("missing.yaml: solver.weights"), std::string::npos) << e;
    EXPECT_NE(e.find("no_such_model.safetensors"), std::string::npos) << e;
  }
  // A truncated model file: the format's message, naming the file, under the scene's key.
  {
    const NetworkScene s;
    const auto size = std::filesystem::file_size(s.weights);
    std::filesystem::resize_file(s.weights, size / 2);
    const SceneConfig config = SceneConfig::load(s.scene);  // the file exists
    const std::string e = scene_error([&] { SceneModel::build(config); });
    EXPECT_NE(e.find(s.scene + ": solver.weights"), std::string::npos) << e;
    EXPECT_NE(e.find("model.safetensors"), std::string::npos) << e;
  }
  // Not a model at all.
  {
    const NetworkScene s;
    std::ofstream(s.weights, std::ios::trunc) << "not a safetensors file";
    const std::string e = scene_error([&] { SceneModel::build(SceneConfig::load(s.scene)); });
    EXPECT_NE(e.find("solver.weights"), std::string::npos) << e;
  }
  // A model saved during the warm-up (normalisers not frozen) cannot be run.
  {
    const NetworkScene s;
    ModelData m = testing::random_model(testing::small_network_config());
    m.normalizers = Normalizers::for_config(m.config);  // empty, not frozen
    save_model(m, s.weights);
    const std::string e = scene_error([&] { SceneModel::build(SceneConfig::load(s.scene)); });
    EXPECT_NE(e.find("not frozen"), std::string::npos) << e;
  }
  // Bad threads.
  {
    const NetworkScene s(", threads: -3");
    const std::string e = scene_error([&] { SceneConfig::load(s.scene); });
    EXPECT_NE(e.find("solver.threads"), std::string::npos) << e;
  }
}

TEST(NetworkSolver, OverrideSwitchesTheSolverAndChecksTheWeights) {
  const NetworkScene s;
  SceneConfig config = SceneConfig::load(s.scene);
  override_solver(config, "newton", "", s.dir.path().string(), "test");
  EXPECT_EQ(config.solver, "newton");
  override_solver(config, "network", "model.safetensors", s.dir.path().string(), "test");
  EXPECT_EQ(config.solver, "network");
  EXPECT_EQ(config.network.weights, s.weights);
  EXPECT_NE(scene_error([&] {
              override_solver(config, "magic", "", "", "test --solver");
            }).find("test --solver: solver 'magic'"),
            std::string::npos);
  EXPECT_NE(scene_error([&] {
              override_solver(config, "network", "nope.safetensors", s.dir.path().string(),
                              "test --weights");
            }).find("test --weights"),
            std::string::npos);
  SceneConfig bare = config;
  bare.solver = "newton";
  bare.network.weights.clear();
  EXPECT_NE(scene_error([&] {
              override_solver(bare, "network", "", "", "test --solver");
            }).find("needs a model"),
            std::string::npos);
}

}  // namespace
}  // namespace hood_cloth
