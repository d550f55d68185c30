// The rest switch of the simulator (scene key `rest`): a garment whose pins and nearby body are
// still and that has stopped moving is held in place with no solver run, wakes on the step its
// pins or nearby body move, ignores a body moving far away, and changes the result by a bounded
// amount against the same run with the switch off.
#include <gtest/gtest.h>

#include "../common/grid_mesh.h"
#include "../common/random_model.h"
#include "../common/temp_dir.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/model/engine.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

// A 7 x 7 cloth (2 cm spacing) pinned at two corners to the frame `hand`, Newton solver.
struct RestScene {
  testing::TempDir dir;
  std::string scene;
  explicit RestScene(const std::string& extra = "") {
    save_mesh(testing::grid_mesh(7, 7, 0.02), dir.file("cloth.obj"));
    scene = dir.write("scene.yaml",
                      "frames:\n  - {name: hand}\n"
                      "garments:\n"
                      "  - name: cloth\n    mesh: cloth.obj\n"
                      "    pins: [{name: edge, frame: hand, vertices: [0, 6]}]\n"
                      "solver: {type: newton, max_iterations: 50}\n" +
                          extra);
  }
};

BodyFrame hand_at(const SceneModel& model, int k, double dz) {
  BodyFrame f = rest_frame(model);
  f.time = k * model.config.dt;
  f.frames.back().translation().z() += dz;
  return f;
}

// Steps with the hand still until the cloth falls asleep; returns the step it did (or -1).
int settle(Simulator& sim, const SceneModel& model, SceneState& state, int max_steps) {
  for (int k = 1; k <= max_steps; ++k) {
    sim.step(state, hand_at(model, k, 0.0));
    if (state.last_reports[0].asleep) return k;
  }
  return -1;
}

TEST(RestSwitch, StillClothSleepsHoldsItsStateAndWakesWhenAPinMoves) {
  const RestScene s;
  const SceneModel model = SceneModel::build(SceneConfig::load(s.scene));
  ASSERT_TRUE(model.config.rest.enabled);  // on by default
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  const int slept = settle(sim, model, state, 400);
  ASSERT_GT(slept, model.config.rest.still_steps) << "the cloth never fell asleep";
  const Points held = state.x_curr[0];
  EXPECT_EQ(state.x_prev[0], held);  // zero velocity from here
  for (int k = 0; k < 10; ++k) {
    sim.step(state, hand_at(model, slept + 1 + k, 0.0));
    EXPECT_TRUE(state.last_reports[0].asleep);
    EXPECT_EQ(state.x_curr[0], held);  // exactly held
  }
  // The hand moves 1 cm: awake on that very step, and the pins follow.
  sim.step(state, hand_at(model, slept + 11, 0.01));
  EXPECT_FALSE(state.last_reports[0].asleep);
  EXPECT_GT(state.last_reports[0].newton.iterations, 0);
  EXPECT_NEAR(state.x_curr[0](0, 2), held(0, 2) + 0.01, 1e-12);
  EXPECT_EQ(state.still_steps[0], 0);
}

TEST(RestSwitch, ChangesTheResultByLessThanTheGarmentSpeedBound) {
  // A garment falls asleep after moving less than garment_speed (0.5 mm) per step for
  // still_steps steps; the reference run keeps creeping towards equilibrium, slower and slower.
  // The bound for the default thresholds: 3 mm (6 x garment_speed) from the run with the switch
  // off, at every step of 8 s (measured: 2.08 mm on the exact grid; 1.3 mm when OBJ files were
  // read through assimp, at float precision).
  const RestScene on;
  const RestScene off("rest: {enabled: false}\n");
  const SceneModel model_on = SceneModel::build(SceneConfig::load(on.scene));
  const SceneModel model_off = SceneModel::build(SceneConfig::load(off.scene));
  EXPECT_FALSE(model_off.config.rest.enabled);
  Simulator sim_on(model_on), sim_off(model_off);
  SceneState a, b;
  sim_on.reset(a);
  sim_off.reset(b);
  int asleep_steps = 0;
  double worst = 0;
  for (int k = 1; k <= 240; ++k) {
    sim_on.step(a, hand_at(model_on, k, 0.0));
    sim_off.step(b, hand_at(model_off, k, 0.0));
    EXPECT_FALSE(b.last_reports[0].asleep);
    asleep_steps += a.last_reports[0].asleep ? 1 : 0;
    worst = std::max(worst, (a.x_curr[0] - b.x_curr[0]).rowwise().norm().maxCoeff());
  }
  EXPECT_GT(asleep_steps, 100);
  EXPECT_LT(worst, 3e-3) << "m, held vs simulated";
}

TEST(RestSwitch, BodyMovingNearWakesTheClothAndFarAwayDoesNot) {
  const RestScene s;
  SceneModel model = SceneModel::build(SceneConfig::load(s.scene));
  // A body patch 3 cm below the cloth's lowest sag and one 2 m away, as one body mesh.
  const TriMesh near = testing::grid_mesh(4, 4, 0.04, -0.15);
  const TriMesh far = testing::grid_mesh(4, 4, 0.04, 0.0, 2.0);
  model.body_rest.resize(near.num_vertices() + far.num_vertices(), 3);
  model.body_rest << near.vertices, far.vertices;
  model.body_faces.resize(near.num_faces() + far.num_faces(), 3);
  model.body_faces << near.faces, (far.faces.array() + near.num_vertices()).matrix();
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  const int slept = settle(sim, model, state, 400);
  ASSERT_GT(slept, 0);
  const auto body_moved = [&](int k, int first, int count, double dx) {
    BodyFrame f = hand_at(model, k, 0.0);
    f.body = state.body.body;
    f.body.middleRows(first, count).col(0).array() += dx;
    return f;
  };
  // The far patch moves 5 mm per step: the cloth sleeps on.
  for (int k = 1; k <= 5; ++k) {
    sim.step(state, body_moved(slept + k, near.num_vertices(), far.num_vertices(), 0.005));
    EXPECT_TRUE(state.last_reports[0].asleep) << k;
  }
  // The near patch moves: awake on that step.
  sim.step(state, body_moved(slept + 6, 0, near.num_vertices(), 0.005));
  EXPECT_FALSE(state.last_reports[0].asleep);

  // Asleep again, the near patch creeps at 0.04 mm per step, under body_speed (0.1 mm): its
  // motion adds up, and the cloth wakes on the step it passes 0.1 mm in all (the third).
  const int again = settle(sim, model, state, 400);
  ASSERT_GT(again, 0);
  int woke = 0;
  for (int k = 1; k <= 10 && woke == 0; ++k) {
    sim.step(state, body_moved(again + k, 0, near.num_vertices(), 0.00004));
    if (!state.last_reports[0].asleep) woke = k;
  }
  EXPECT_EQ(woke, 3);
}

TEST(RestSwitch, SleepingGarmentsLeaveTheNetworkBatch) {
  // A random network never settles a garment, so let any speed count as still: after
  // still_steps steps with nothing moving both garments sleep and the engine runs no more.
  testing::TempDir dir;
  save_mesh(testing::grid_mesh(5, 5, 0.02), dir.file("a.obj"));
  save_mesh(testing::grid_mesh(4, 3, 0.02, 0.5), dir.file("b.obj"));
  save_model(testing::random_model(testing::small_network_config()), dir.file("m.safetensors"));
  const std::string scene =
      dir.write("scene.yaml",
                "frames:\n  - {name: hand}\n"
                "garments:\n"
                "  - {name: a, mesh: a.obj, pins: [{name: p, frame: hand, vertices: [0]}]}\n"
                "  - {name: b, mesh: b.obj}\n"
                "solver: {type: network, weights: m.safetensors}\n"
                "rest: {still_steps: 3, garment_speed: 1.0e+3}\n");
  const SceneModel model = SceneModel::build(SceneConfig::load(scene));
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  for (int k = 1; k <= 3; ++k) sim.step(state, hand_at(model, k, 0.0));
  EXPECT_EQ(sim.engine()->stats().steps, 2);  // the third step slept
  EXPECT_TRUE(state.last_reports[0].asleep);
  EXPECT_TRUE(state.last_reports[1].asleep);
  // The hand moves: only garment a wakes, and the batch holds only its vertices.
  sim.step(state, hand_at(model, 4, 0.002));
  EXPECT_FALSE(state.last_reports[0].asleep);
  EXPECT_TRUE(state.last_reports[1].asleep);
  EXPECT_EQ(sim.engine()->stats().steps, 3);
  EXPECT_EQ(sim.engine()->stats().num_cloth, 25);
  EXPECT_TRUE(state.x_curr[0].allFinite());
}

TEST(RestSwitch, InvalidKeysFailNamingTheKey) {
  const auto error = [](const std::string& rest) {
    const RestScene s(rest);
    try {
      SceneConfig::load(s.scene);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("rest: {still_steps: 0}\n").find("rest.still_steps"), std::string::npos);
  EXPECT_NE(error("rest: {body_speed: -1}\n").find("rest.body_speed"), std::string::npos);
  EXPECT_NE(error("rest: {sleep: true}\n").find("sleep"), std::string::npos);
}

}  // namespace
}  // namespace hood_cloth
