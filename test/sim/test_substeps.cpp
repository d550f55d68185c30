// Adaptive substeps of the Newton reference (SubstepConfig) and the body interpolation they use:
// a jerk too fast for one implicit step is solved as n substeps that are exactly n steps of
// dt / n from the same velocity; a slow step is unchanged to the bit; a URDF body between two
// poses is the body posed at the joint angle between them.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "../common/grid_mesh.h"
#include "../common/temp_dir.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

// A 7 x 7 cloth (2 cm spacing) hanging from two corners held by the frame `hand`, no body.
std::string hand_scene(testing::TempDir& dir, const std::string& name, const std::string& dt,
                       const std::string& solver_keys) {
  save_mesh(testing::grid_mesh(7, 7, 0.02), dir.file("cloth.obj"));
  return dir.write(name, "dt: " + dt +
                             "\n"
                             "frames:\n  - {name: hand}\n"
                             "garments:\n"
                             "  - name: cloth\n    mesh: cloth.obj\n"
                             "    pins: [{name: edge, frame: hand, vertices: [0, 6]}]\n"
                             "solver: {type: newton, max_iterations: 100" +
                             solver_keys +
                             "}\n"
                             "rest: {enabled: false}\n");
}

BodyFrame hand_at(const SceneModel& model, double time, double dx) {
  BodyFrame f = rest_frame(model);
  f.time = time;
  f.frames.back().translation().x() += dx;
  return f;
}

TEST(Substeps, AJerkIsSolvedAsStepsOfASmallerTimeStepFromTheSameVelocity) {
  testing::TempDir dir;
  const SceneModel coarse =
      SceneModel::build(SceneConfig::load(hand_scene(dir, "coarse.yaml", "0.04", "")));
  ASSERT_EQ(coarse.config.substeps.max, 8);  // on by default
  Simulator sim(coarse);
  SceneState state;
  sim.reset(state);
  for (int k = 1; k <= 5; ++k) sim.step(state, hand_at(coarse, 0.04 * k, 0.0));
  EXPECT_EQ(state.last_reports[0].substeps, 1);
  const SceneState before = state;
  // The hand jerks 15 cm sideways within one step: one implicit step stretches the cloth far
  // more than the bound allows.
  const BodyFrame jerk = hand_at(coarse, 0.24, 0.15);
  sim.step(state, jerk);
  const int n = state.last_reports[0].substeps;
  ASSERT_GT(n, 1);
  ASSERT_LE(n, 8);
  EXPECT_TRUE(state.last_reports[0].newton.converged);

  // The same step as n steps of dt / n with the hand moving linearly, from the same velocity,
  // with substeps off: the same positions and the same final velocity.
  const SceneModel fine = SceneModel::build(SceneConfig::load(
      hand_scene(dir, "fine.yaml", fmt::format("{:.17g}", 0.04 / n), ", max_substeps: 1")));
  Simulator fine_sim(fine);
  SceneState f;
  fine_sim.reset(f);
  f.body = before.body;
  f.x_curr = before.x_curr;
  f.x_prev[0] = before.x_curr[0] - (before.x_curr[0] - before.x_prev[0]) / n;
  for (int k = 1; k <= n; ++k) {
    fine_sim.step(f, hand_at(fine, 0.20 + 0.04 * k / n, 0.15 * k / n));
  }
  EXPECT_LT((state.x_curr[0] - f.x_curr[0]).cwiseAbs().maxCoeff(), 1e-9);
  const Points v_coarse = (state.x_curr[0] - state.x_prev[0]) / 0.04;
  const Points v_fine = (f.x_curr[0] - f.x_prev[0]) / (0.04 / n);
  EXPECT_LT((v_coarse - v_fine).cwiseAbs().maxCoeff(), 1e-6);
  // The finer solve is what bounds the stretch: one whole step of the jerk stretches more.
  const SceneModel whole = SceneModel::build(
      SceneConfig::load(hand_scene(dir, "whole.yaml", "0.04", ", max_substeps: 1")));
  Simulator whole_sim(whole);
  SceneState w = before;
  whole_sim.step(w, jerk);
  EXPECT_EQ(w.last_reports[0].substeps, 1);
  EXPECT_GT(w.last_reports[0].max_edge_stretch, state.last_reports[0].max_edge_stretch);
}

TEST(Substeps, StepsBelowTheBoundAreUnchanged) {
  testing::TempDir dir;
  const SceneModel on =
      SceneModel::build(SceneConfig::load(hand_scene(dir, "on.yaml", "0.04", "")));
  const SceneModel off = SceneModel::build(
      SceneConfig::load(hand_scene(dir, "off.yaml", "0.04", ", max_substeps: 1")));
  Simulator sim_on(on), sim_off(off);
  SceneState a, b;
  sim_on.reset(a);
  sim_off.reset(b);
  for (int k = 1; k <= 20; ++k) {
    // A slow sway of the hand, 1 mm per step at most.
    const double dx = 0.01 * std::sin(0.1 * k);
    sim_on.step(a, hand_at(on, 0.04 * k, dx));
    sim_off.step(b, hand_at(off, 0.04 * k, dx));
    ASSERT_EQ(a.last_reports[0].substeps, 1) << "step " << k;
    ASSERT_EQ(a.x_curr[0], b.x_curr[0]) << "step " << k;
    ASSERT_EQ(a.x_prev[0], b.x_prev[0]) << "step " << k;
  }
}

TEST(Substeps, InvalidKeysFailNamingTheKey) {
  testing::TempDir dir;
  for (const auto& [keys, key] :
       {std::pair<std::string, std::string>{", max_substeps: 0", "solver.max_substeps"},
        {", max_substeps: 65", "solver.max_substeps"},
        {", substep_strain: 0", "solver.substep_strain"},
        {", substep_strain: -1", "solver.substep_strain"}}) {
    try {
      SceneConfig::load(hand_scene(dir, "bad.yaml", "0.04", keys));
      ADD_FAILURE() << keys << ": no error";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(Substeps, AUrdfBodyBetweenTwoPosesIsTheBodyAtTheAngleBetween) {
  testing::TempDir dir;
  dir.write("arm.urdf",
            "<robot name=\"arm\">\n"
            "  <link name=\"base\"><collision><geometry><box size=\"0.1 0.1 0.1\"/></geometry>"
            "</collision></link>\n"
            "  <link name=\"arm\"><collision><origin xyz=\"0.3 0 0\"/>"
            "<geometry><box size=\"0.4 0.05 0.05\"/></geometry></collision></link>\n"
            "  <joint name=\"elbow\" type=\"revolute\"><parent link=\"base\"/>"
            "<child link=\"arm\"/><origin xyz=\"0 0 0.2\"/><axis xyz=\"0 0 1\"/>"
            "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\n"
            "</robot>\n");
  save_mesh(testing::grid_mesh(4, 4, 0.02), dir.file("cloth.obj"));
  const SceneModel model = SceneModel::build(
      SceneConfig::load(dir.write("scene.yaml",
                                  "body: {type: urdf, urdf: arm.urdf, root_frame: base}\n"
                                  "frames:\n  - {name: hand}\n"
                                  "garments:\n  - {name: cloth, mesh: cloth.obj}\n"
                                  "solver: {type: newton}\n")));
  ASSERT_TRUE(model.body.has_value());
  const auto pose = [&](double angle, double time) {
    BodyFrame f;
    pose_body_frame(model, Eigen::VectorXd::Constant(1, angle), Isometry::Identity(), {}, time, f);
    return f;
  };
  const BodyFrame a = pose(0.0, 1.0), b = pose(1.2, 2.0), mid = pose(0.3, 1.25);
  BodyFrame out;
  interpolate_body_frame(model, a, b, 0.25, out);
  EXPECT_DOUBLE_EQ(out.time, 1.25);
  ASSERT_EQ(out.body.rows(), mid.body.rows());
  // Rigid in the link: a linear blend of the vertices would cut the arc's chord instead.
  EXPECT_LT((out.body - mid.body).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_EQ(out.frames.size(), mid.frames.size());
  for (size_t i = 0; i < out.frames.size(); ++i) {
    EXPECT_TRUE(out.frames[i].isApprox(mid.frames[i], 1e-12)) << model.frame_names[i];
  }
  const Points chord = 0.75 * a.body + 0.25 * b.body;
  EXPECT_GT((chord - mid.body).cwiseAbs().maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace hood_cloth
