// The short stress suite (issue 7; seconds, in the test command): a cloth hanging beside a box
// body under abuse, with the Newton reference and with the network solver behind its fallback
// guard. For each case: no NaN, bounded strain, and after a teleport the frames until no vertex
// is deeper than 2 mm in the body. The full suite (10,000-frame rollouts of every garment) is
// not part of the tests.
#include <gtest/gtest.h>

#include <cmath>

#include "../common/grid_mesh.h"
#include "../common/random_model.h"
#include "../common/temp_dir.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

// A 9 x 9 cloth (2 cm spacing, 16 cm square) pinned at its top corners to `hand`, hanging in the
// x-z plane at y = 0 (vertex j * 9 + i at x = 0.02 i, z = -0.02 j); a 20 cm box body whose face
// is 1 cm behind the cloth (y from 0.01 to 0.21), its top 3 cm below the pins.
struct StressScene {
  testing::TempDir dir;
  std::string weights;
  StressScene() {
    TriMesh cloth = testing::grid_mesh(9, 9, 0.02);
    for (int v = 0; v < cloth.num_vertices(); ++v) {
      const double y = cloth.vertices(v, 1);
      cloth.vertices(v, 1) = 0.0;
      cloth.vertices(v, 2) = -y;
    }
    cloth.faces.col(1).swap(cloth.faces.col(2));  // keep the normals facing -y, away from the box
    save_mesh(cloth, dir.file("cloth.obj"));
    weights = dir.file("m.safetensors");
    save_model(testing::random_model(testing::small_network_config()), weights);
  }
  SceneModel model(const std::string& solver, const std::string& extra = "") const {
    const std::string scene =
        dir.write(solver + ".yaml",
                  "frames:\n  - {name: hand}\n"
                  "garments:\n"
                  "  - name: cloth\n    mesh: cloth.obj\n"
                  "    pins: [{name: top, frame: hand, vertices: [0, 8]}]\n" +
                      extra + "solver: {type: " + solver + ", weights: m.safetensors}\n");
    SceneModel m = SceneModel::build(SceneConfig::load(scene));
    TriMesh box = make_box(Vec3(0.2, 0.2, 0.2));
    box.vertices.col(0).array() += 0.08;
    box.vertices.col(1).array() += 0.11;
    box.vertices.col(2).array() -= 0.13;  // top 3 cm below the pins
    m.body_faces = box.faces;
    m.body_rest = box.vertices;
    return m;
  }
};

struct Outcome {
  int non_finite_steps = 0;
  double max_strain = 0;
  int frames_to_recover = -1;  // after the teleport: until max penetration <= 2 mm
};

// Runs `frames` steps; at frame `teleport` the body jumps by `jump` (m) and stays there.
Outcome run(const SceneModel& model, int frames, int teleport, const Vec3& jump) {
  Simulator sim(model);
  SceneState state;
  sim.reset(state);
  Outcome o;
  for (int k = 1; k <= frames; ++k) {
    BodyFrame f = rest_frame(model);
    f.time = k * model.config.dt;
    if (teleport > 0 && k >= teleport) f.body.rowwise() += jump.transpose();
    sim.step(state, f);
    const GarmentStepReport& r = state.last_reports[0];
    if (!r.finite || !state.x_curr[0].allFinite()) ++o.non_finite_steps;
    o.max_strain = std::max(o.max_strain, r.max_edge_strain);
    if (teleport > 0 && k >= teleport && o.frames_to_recover < 0 && r.max_penetration <= 2e-3) {
      o.frames_to_recover = k - teleport;
    }
  }
  return o;
}

TEST(Stress, NewtonRecoversFromTheBodyTeleportedIntoTheCloth) {
  // Before frame 20 the box sits 0.5 m behind the cloth; then it jumps 0.52 m in one frame and
  // lands with its face 1 cm through the cloth's plane: the cloth's lower part is inside it.
  const StressScene s;
  SceneModel model = s.model("newton");
  model.body_rest.col(1).array() += 0.5;
  const Outcome o = run(model, 40, 20, Vec3(0.0, -0.52, 0.0));
  EXPECT_EQ(o.non_finite_steps, 0);
  ASSERT_GE(o.frames_to_recover, 0) << "still inside the body 20 frames after the teleport";
  EXPECT_LE(o.frames_to_recover, 5);
  EXPECT_LT(o.max_strain, 0.5);
  std::printf("Newton: recovered %d frame(s) after the teleport, max strain %.1f%%\n",
              o.frames_to_recover, 100 * o.max_strain);
}

TEST(Stress, NewtonStaysFiniteAtLargeStepsAndExtremeMaterials) {
  const StressScene s;
  // dt 1/15 s (twice the training dt), and materials 2x beyond the training ranges' bounds.
  const std::string soft =
      "    material: {area_density: 1.4, mu: 7954, lambda: 1767, bending: 3.2e-8}\n";
  const std::string stiff =
      "    material: {area_density: 0.0217, mu: 127272, lambda: 186668, bending: 2.6e-3}\n";
  for (const std::string& material : {soft, stiff}) {
    for (const std::string dt : {"0.0333333333333333", "0.0666666666666667"}) {
      const std::string scene =
          s.dir.write("m.yaml", "dt: " + dt +
                                    "\nframes:\n  - {name: hand}\n"
                                    "garments:\n"
                                    "  - name: cloth\n    mesh: cloth.obj\n"
                                    "    pins: [{name: top, frame: hand, vertices: [0, 8]}]\n" +
                                    material + "solver: {type: newton}\n");
      SceneModel model = SceneModel::build(SceneConfig::load(scene));
      const Outcome o = run(model, 30, 0, Vec3::Zero());
      EXPECT_EQ(o.non_finite_steps, 0) << material << " dt " << dt;
      // Bounded even for the soft, heavy cloth.
      EXPECT_LT(o.max_strain, 1.0) << material << " dt " << dt;
    }
  }
}

TEST(Stress, TheNetworkBehindItsGuardNeverPublishesGarbage) {
  // A random network is the worst network there is: every step it would publish is checked,
  // and those beyond the bounds are Newton's instead. Teleport included.
  const StressScene s;
  SceneModel model = s.model("network");
  model.body_rest.col(1).array() += 0.5;
  const Outcome o = run(model, 30, 10, Vec3(0.0, -0.52, 0.0));
  EXPECT_EQ(o.non_finite_steps, 0);
  EXPECT_LE(o.max_strain, model.config.fallback.max_edge_strain + 1e-12);
  ASSERT_GE(o.frames_to_recover, 0);
  std::printf(
      "network behind the guard: recovered %d frame(s) after the teleport, max strain "
      "%.1f%%\n",
      o.frames_to_recover, 100 * o.max_strain);
}

}  // namespace
}  // namespace hood_cloth
