// The network guard of the simulator (scene key `fallback`): a network step that is not finite,
// or breaks the strain bound, is replaced by Newton's step of the same state, exactly; within
// the bounds the network's step is kept; with the guard off garbage goes through.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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

TEST(NetworkFallback, APinInsideTheBodyIsReportedApartFromTheFreeVertices) {
  // A 6 x 6 cloth (2 cm spacing, z = 0) pinned at vertex 0, which a static box body holds 10 mm
  // inside its corner: no solver can move a pinned vertex, so the guard's bound is on the free
  // vertices' penetration, reported beside the deepest vertex's.
  testing::TempDir dir;
  save_mesh(testing::grid_mesh(6, 6, 0.02), dir.file("cloth.obj"));
  TriMesh box = make_box(Vec3(0.12, 0.12, 0.12));
  box.vertices.col(0).array() -= 0.05;
  box.vertices.col(1).array() -= 0.05;
  save_mesh(box, dir.file("box_0.obj"));
  save_mesh(box, dir.file("box_1.obj"));
  const std::string scene =
      dir.write("scene.yaml",
                "body: {type: mesh_sequence, mesh_pattern: box_%d.obj, mesh_fps: 1}\n"
                "frames:\n  - {name: hand}\n"
                "garments:\n"
                "  - name: cloth\n    mesh: cloth.obj\n"
                "    pins: [{name: corner, frame: hand, vertices: [0]}]\n"
                "solver: {type: newton}\n");
  const SceneModel model = SceneModel::build(SceneConfig::load(scene));
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  for (int k = 1; k <= 3; ++k) {
    BodyFrame f = rest_frame(model);
    f.time = k * model.config.dt;
    sim.step(state, f);
    const GarmentStepReport& r = state.last_reports[0];
    EXPECT_EQ(r.deepest_vertex, 0) << "step " << k;
    EXPECT_NEAR(r.max_penetration, 0.01, 1e-9) << "step " << k;
    EXPECT_LT(r.max_free_penetration, 2e-3) << "step " << k;
  }
}

}  // namespace
}  // namespace hood_cloth
