// The network guard of the simulator (scene key `fallback`): a network step that is not finite,
// or breaks the strain bound, is replaced by Newton's step of the same state, exactly; within
// the bounds the network's step is kept; with the guard off garbage goes through.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../common/grid_mesh.h"
#include "../common/random_model.h"
#include "../common/temp_dir.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

// A 6 x 6 cloth pinned at two corners to `hand`, on a random network (or Newton).
struct GuardScene {
  testing::TempDir dir;
  std::string weights;
  explicit GuardScene(bool nan_decoder = false) {
    save_mesh(testing::grid_mesh(6, 6, 0.02), dir.file("cloth.obj"));
    ModelData model = testing::random_model(testing::small_network_config());
    if (nan_decoder) {
      // The decoder's last bias (no ReLU after it, which could swallow the NaN).
      const int last = testing::small_network_config().mlp_hidden_layers;
      Tensor& bias = model.parameters.at("decoder.linear" + std::to_string(last) + ".bias");
      auto* values = reinterpret_cast<float*>(bias.bytes.data());
      values[0] = std::numeric_limits<float>::quiet_NaN();
    }
    weights = dir.file("m.safetensors");
    save_model(model, weights);
  }
  std::string scene(const std::string& solver, const std::string& extra,
                    const std::string& solver_extra = "") const {
    return dir.write(solver + ".yaml",
                     "frames:\n  - {name: hand}\n"
                     "garments:\n"
                     "  - name: cloth\n    mesh: cloth.obj\n"
                     "    pins: [{name: edge, frame: hand, vertices: [0, 5]}]\n"
                     "solver: {type: " +
                         solver + ", weights: m.safetensors" + solver_extra + "}\n" + extra);
  }
};

BodyFrame hand_at(const SceneModel& model, int k) {
  BodyFrame f = rest_frame(model);
  f.time = k * model.config.dt;
  f.frames.back().translation().z() += 0.002 * k;
  return f;
}

// Steps `network` and a Newton simulator of the same scene from the same states: every step
// whose report says fallback must equal Newton's step exactly.
void expect_newton_steps(const std::string& network_scene, const std::string& newton_scene,
                         const char* reason) {
  const SceneModel net_model = SceneModel::build(SceneConfig::load(network_scene));
  const SceneModel newton_model = SceneModel::build(SceneConfig::load(newton_scene));
  Simulator net(net_model), newton(newton_model);
  SceneState a, b;
  net.reset(a);
  for (int k = 1; k <= 4; ++k) {
    b = a;  // Newton from the network simulator's state
    net.step(a, hand_at(net_model, k));
    newton.step(b, hand_at(newton_model, k));
    const GarmentStepReport& r = a.last_reports[0];
    ASSERT_TRUE(r.fallback) << "step " << k;
    EXPECT_STREQ(r.fallback_reason, reason);
    EXPECT_TRUE(r.finite);
    EXPECT_EQ(a.x_curr[0], b.x_curr[0]) << "step " << k;
    EXPECT_GT(r.newton.iterations, 0);
    EXPECT_TRUE(r.energy_reported);  // Newton's report, whatever solver.report_energy says
    EXPECT_EQ(a.fallback_steps[0], k);
  }
}

TEST(NetworkFallback, NonFiniteStepsAreReplacedByNewtonsStep) {
  const GuardScene s(true);
  expect_newton_steps(s.scene("network", ""), s.scene("newton", ""), "non-finite");
  // With the guard off the NaN goes through (and the node withholds it, cloth_node.cpp).
  const SceneModel off =
      SceneModel::build(SceneConfig::load(s.scene("network", "fallback: {enabled: false}\n")));
  Simulator sim(off);
  SceneState state;
  sim.reset(state);
  sim.step(state, hand_at(off, 1));
  EXPECT_FALSE(state.last_reports[0].finite);
  EXPECT_FALSE(state.last_reports[0].fallback);
}

TEST(NetworkFallback, StrainBeyondTheBoundIsReplacedAndWithinItKept) {
  const GuardScene s;
  // Any stretch at all breaks a bound of 1e-9: every step is Newton's.
  expect_newton_steps(s.scene("network", "fallback: {max_edge_strain: 1.0e-9}\n"),
                      s.scene("newton", ""), "edge strain");
  // Without the energy report the potential is prepared only for the fallback: same steps.
  expect_newton_steps(
      s.scene("network", "fallback: {max_edge_strain: 1.0e-9}\n", ", report_energy: false"),
      s.scene("newton", ""), "edge strain");
  // Within loose bounds the random network's steps stand (it is garbage: the default bound of
  // 100% strain replaces them).
  const SceneModel model = SceneModel::build(SceneConfig::load(
      s.scene("network", "fallback: {max_edge_strain: 1.0e+6, max_penetration: 1.0e+6}\n")));
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  for (int k = 1; k <= 3; ++k) {
    sim.step(state, hand_at(model, k));
    EXPECT_FALSE(state.last_reports[0].fallback) << state.last_reports[0].max_edge_strain;
    EXPECT_EQ(state.last_reports[0].newton.iterations, 0);
  }
  EXPECT_EQ(state.fallback_steps[0], 0);
}

TEST(NetworkFallback, InvalidBoundsFailNamingTheKey) {
  const GuardScene s;
  try {
    SceneConfig::load(s.scene("network", "fallback: {max_edge_strain: -1}\n"));
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("fallback.max_edge_strain"), std::string::npos)
        << e.what();
  }
}

// A 6 x 6 cloth (2 cm spacing, z = 0) pinned at vertex 0 to a still frame that holds it 10 mm
// inside the corner of a static box body (x, y up to 0.01 m): the scene text for `pin_keys`.
std::string pin_in_box_scene(testing::TempDir& dir, const std::string& pin_keys) {
  save_mesh(testing::grid_mesh(6, 6, 0.02), dir.file("cloth.obj"));
  TriMesh box = make_box(Vec3(0.12, 0.12, 0.12));
  box.vertices.col(0).array() -= 0.05;
  box.vertices.col(1).array() -= 0.05;
  save_mesh(box, dir.file("box_0.obj"));
  save_mesh(box, dir.file("box_1.obj"));
  return dir.write("scene.yaml",
                   "body: {type: mesh_sequence, mesh_pattern: box_%d.obj, mesh_fps: 1}\n"
                   "frames:\n  - {name: hand}\n"
                   "garments:\n"
                   "  - name: cloth\n    mesh: cloth.obj\n"
                   "    pins: [{name: corner, frame: hand, vertices: [0]" +
                       pin_keys +
                       "}]\n"
                       "solver: {type: newton}\n");
}

// Three steps of that scene with the box and the hand still: each step's report, and the
// pinned vertex's position after each.
struct StillSteps {
  std::vector<GarmentStepReport> reports;
  std::vector<Vec3> pinned;
  double collision_eps = 0;
};
StillSteps three_still_steps(const std::string& pin_keys) {
  testing::TempDir dir;
  const SceneModel model = SceneModel::build(SceneConfig::load(pin_in_box_scene(dir, pin_keys)));
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  StillSteps out;
  out.collision_eps = model.config.physics.collision_eps;
  for (int k = 1; k <= 3; ++k) {
    BodyFrame f = rest_frame(model);
    f.time = k * model.config.dt;
    sim.step(state, f);
    out.reports.push_back(state.last_reports[0]);
    out.pinned.push_back(state.x_curr[0].row(0).transpose());
  }
  return out;
}

TEST(NetworkFallback, APinInsideTheBodyIsReportedApartFromTheFreeVertices) {
  // With the rigid offset kept (outside_body: false) no solver can move the pinned vertex out,
  // so the guard's bound is on the free vertices' penetration, reported beside the deepest's.
  const StillSteps run = three_still_steps(", outside_body: false");
  for (const GarmentStepReport& r : run.reports) {
    EXPECT_EQ(r.deepest_vertex, 0);
    EXPECT_NEAR(r.max_penetration, 0.01, 1e-9);
    EXPECT_LT(r.max_free_penetration, 2e-3);
    EXPECT_EQ(r.pins_lifted, 0);
  }
}

TEST(PinTargets, ATargetInsideTheBodyIsLiftedOntoItsSurface) {
  // By default the same pin rides on the box: its target is lifted out through the nearest
  // face (x = 0.01 or y = 0.01) to collision_eps outside, and nothing is inside the body.
  const StillSteps run = three_still_steps("");
  const double eps = run.collision_eps;
  for (size_t k = 0; k < run.reports.size(); ++k) {
    const GarmentStepReport& r = run.reports[k];
    EXPECT_EQ(r.pins_lifted, 1) << "step " << k;
    EXPECT_NEAR(r.max_pin_lift, 0.01 + eps, 1e-9) << "step " << k;
    EXPECT_EQ(r.inside_vertices, 0) << "step " << k;
    EXPECT_EQ(r.max_penetration, 0.0) << "step " << k;
    const Vec3& p = run.pinned[k];
    EXPECT_NEAR(std::max(p.x(), p.y()), 0.01 + eps, 1e-9) << p.transpose();
    EXPECT_NEAR(std::min(p.x(), p.y()), 0.0, 1e-9) << p.transpose();
    EXPECT_NEAR(p.z(), 0.0, 1e-9);
  }
}

TEST(PinTargets, LiftOutOfBodyLeavesOutsidePointsAndClimbsOutOfCreases) {
  // A unit box: a point outside (or beyond the search radius) does not move; one 0.1 m inside
  // its top face is lifted to `clearance` above it.
  const TriMesh box = make_box(Vec3(1.0, 1.0, 1.0));
  const TriangleBVH bvh(box.vertices, box.faces);
  Vec3 outside(0.0, 0.0, 0.7);
  EXPECT_EQ(lift_out_of_body(outside, bvh, 1.0, 0.002), 0.0);
  EXPECT_EQ(outside, Vec3(0.0, 0.0, 0.7));
  Vec3 inside(0.1, -0.2, 0.4);
  EXPECT_NEAR(lift_out_of_body(inside, bvh, 1.0, 0.002), 0.102, 1e-12);
  EXPECT_TRUE(inside.isApprox(Vec3(0.1, -0.2, 0.502), 1e-12)) << inside.transpose();
  // Near an edge of the box the nearest face is one of the two; the lifted point is outside
  // both, with nothing nearer inside.
  Vec3 corner(0.45, 0.0, 0.46);
  EXPECT_GT(lift_out_of_body(corner, bvh, 1.0, 0.002), 0.0);
  EXPECT_EQ(count_inside(Points(corner.transpose()), bvh, 1.0), 0) << corner.transpose();
}

}  // namespace
}  // namespace hood_cloth
