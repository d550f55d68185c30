#include <gtest/gtest.h>

#include "../common/temp_dir.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {
namespace {

using testing::TempDir;

const char* kSquareObj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

std::string expect_scene_error(const std::string& path) {
  try {
    SceneConfig::load(path);
  } catch (const SceneError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no SceneError for " << path;
  return "";
}

TEST(SceneConfig, ReadsEveryKeyAndResolvesPaths) {
  TempDir dir;
  dir.write("garments/square.obj", kSquareObj);
  dir.write("garments/square.yaml",
            "name: square\nmesh: square.obj\nmaterial: {mu: 30000}\n"
            "pins:\n  - {name: corner, frame: gripper, vertices: [0, 3]}\n");
  const auto scene = dir.write(
      "scenes/s.yaml",
      "name: test\n"
      "dt: 0.02\n"
      "frames:\n  - {name: gripper, rest_pose: {xyz: [1, 2, 3], rpy: [0, 0, 1.5707963267948966]}}\n"
      "garments:\n  - file: ../garments/square.yaml\n    material: {bending: 1e-6}\n"
      "physics: {collision_weight: 1000}\n"
      "solver: {type: newton, max_iterations: 7, contact_rounds: 1}\n");
  const SceneConfig cfg = SceneConfig::load(scene);
  EXPECT_EQ(cfg.name, "test");
  EXPECT_DOUBLE_EQ(cfg.dt, 0.02);
  EXPECT_EQ(cfg.body.type, "none");
  ASSERT_EQ(cfg.garments.size(), 1u);
  const auto& g = cfg.garments[0];
  EXPECT_EQ(g.name, "square");
  EXPECT_EQ(g.mesh, dir.file("garments/square.obj"));
  EXPECT_DOUBLE_EQ(g.material.mu, 30000);      // from the garment file
  EXPECT_DOUBLE_EQ(g.material.bending, 1e-6);  // overridden by the scene
  EXPECT_DOUBLE_EQ(g.material.lambda, Material().lambda);
  ASSERT_EQ(g.pins.size(), 1u);
  EXPECT_EQ(g.pins[0].vertices, (std::vector<int>{0, 3}));
  ASSERT_EQ(cfg.frames.size(), 1u);
  EXPECT_TRUE(cfg.frames[0].rest_pose.translation().isApprox(Vec3(1, 2, 3)));
  EXPECT_TRUE((cfg.frames[0].rest_pose.linear() * Vec3::UnitX()).isApprox(Vec3::UnitY(), 1e-12));
  EXPECT_DOUBLE_EQ(cfg.physics.collision_weight, 1000);
  EXPECT_EQ(cfg.newton.max_iterations, 7);
  EXPECT_EQ(cfg.newton.contact_rounds, 1);
  // Scenes refresh contacts unless they say otherwise; the solver itself keeps the method's.
  EXPECT_EQ(SceneConfig().newton.contact_rounds, 6);
  EXPECT_EQ(NewtonOptions().contact_rounds, 0);
}

TEST(SceneConfig, ErrorsNameTheFileKeyAndReason) {
  TempDir dir;
  dir.write("square.obj", kSquareObj);
  const std::string garment = "garments:\n  - {name: g, mesh: square.obj}\n";
  struct Case {
    std::string yaml, expected;
  };
  const std::vector<Case> cases = {
      {"dt: -1\n" + garment, "dt: -1 s is not in (0, 1]"},
      {"dtt: 0.1\n" + garment, "unknown key 'dtt'"},
      {"dt: fast\n" + garment, "cannot read 'fast' as a number"},
      {"garments: []\n", "at least one garment"},
      {"garments:\n  - {name: g, mesh: missing.obj}\n", "missing.obj' does not exist"},
      {"garments:\n  - {name: g, mesh: square.obj}\n  - {name: g, mesh: square.obj}\n",
       "garment 'g' given twice"},
      {"garments:\n  - {name: g, mesh: square.obj, material: {mu: -5}}\n", "mu"},
      {"garments:\n  - {name: g, mesh: square.obj, pins: [{name: p, frame: f, vertices: []}]}\n",
       "pin set 'p' has no vertices"},
      {"body: {type: robot}\n" + garment, "'robot' is not one of"},
      {"body: {type: urdf}\n" + garment, "needs 'urdf'"},
      {"frames: [{name: a, rest_pose: {xyz: [1, 2]}}]\n" + garment, "list of 3 numbers"},
      {"solver: {type: magic}\n" + garment, "'magic' is not one of newton, network"},
      {"solver: {contact_rounds: -1}\n" + garment, "solver: contact_rounds must be >= 0, got -1"},
      {"solver: {precision: half}\n" + garment,
       "solver.precision: 'half' is not one of float32, bfloat16"},
      {"[1, 2\n", "not valid YAML"},
      {"body: {type: mesh_sequence, mesh_pattern: square.obj}\n" + garment,
       "body.mesh_pattern: 'square.obj': the file name needs exactly one integer conversion"},
      {"body: {type: mesh_sequence, mesh_pattern: b_%999999d.obj}\n" + garment,
       "needs exactly one integer conversion"},
      {"body: {type: mesh_sequence, mesh_pattern: b_%d_%d.obj}\n" + garment,
       "needs exactly one integer conversion"},
      {"body: {type: mesh_sequence, mesh_pattern: b_%03d.obj}\n" + garment,
       "'b_%03d.obj': no file for frame 0 or 1"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto path = dir.write("scene" + std::to_string(i) + ".yaml", cases[i].yaml);
    const auto message = expect_scene_error(path);
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(cases[i].expected), std::string::npos)
        << "case " << i << ": " << message;
  }
  EXPECT_NE(expect_scene_error(dir.file("nope.yaml")).find("file not found"), std::string::npos);
}

// Found by fuzz_scene: a mapping key that is not a scalar ({[0, 0, 1]: x}) escaped as
// yaml-cpp's TypedBadConversion instead of a SceneError.
TEST(SceneConfig, NonScalarKeysAreSceneErrors) {
  TempDir dir;
  dir.write("square.obj", kSquareObj);
  const std::string garment = "garments:\n  - {name: g, mesh: square.obj}\n";
  const std::string path =
      dir.write("s.yaml", "frames:\n  - {name: f, rest_pose: {[0, 0, 1]: 1}}\n" + garment);
  const std::string what = expect_scene_error(path);
  EXPECT_NE(what.find("frames.0.rest_pose: a key is not a string"), std::string::npos) << what;
  try {
    SceneConfig::parse("{[1, 2]: 3}\n", dir.file("t.yaml"));
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("(top level): a key is not a string"), std::string::npos)
        << e.what();
  }
}

TEST(SceneConfig, AMeshPatternResolvesThroughItsFirstFrame) {
  TempDir dir;
  dir.write("garments/square.obj", kSquareObj);
  dir.write("bodies/b_0001.obj", kSquareObj);  // frame 1 first: frame 0 is optional
  const auto scene = dir.write("scenes/s.yaml",
                               "body: {type: mesh_sequence, mesh_pattern: ../bodies/b_%04d.obj}\n"
                               "garments:\n  - {name: g, mesh: ../garments/square.obj}\n");
  const SceneConfig cfg = SceneConfig::load(scene);
  EXPECT_EQ(cfg.body.mesh_pattern, dir.file("bodies/b_%04d.obj"));
}

TEST(SceneConfig, ParseReadsTextAsTheFileAtPath) {
  TempDir dir;
  dir.write("garments/square.obj", kSquareObj);
  const std::string text = "name: t\ngarments:\n  - {name: g, mesh: square.obj}\n";
  const SceneConfig cfg = SceneConfig::parse(text, dir.file("garments/not_written.yaml"));
  EXPECT_EQ(cfg.name, "t");
  ASSERT_EQ(cfg.garments.size(), 1u);
  EXPECT_EQ(cfg.garments[0].mesh, dir.file("garments/square.obj"));
  try {
    SceneConfig::parse("a: [1, 2\n", dir.file("bad.yaml"));
    ADD_FAILURE() << "no SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml: not valid YAML"), std::string::npos)
        << e.what();
  }
}

TEST(SceneConfig, FindsThePackageRoot) {
  TempDir dir;
  dir.write("pkg/package.xml", "<package/>");
  dir.write("pkg/meshes/a.stl", "");
  EXPECT_EQ(find_package_root(dir.file("pkg/meshes/a.stl")), dir.file("pkg"));
  EXPECT_EQ(find_package_root(dir.file("pkg")), dir.file("pkg"));
}

// hood_sim's solver line and the node's diagnostics both name the corrections this way.
TEST(SceneConfig, TheNetworksStepCorrectionsAreNamedInOrder) {
  NetworkSolverConfig network;
  EXPECT_EQ(network.describe_step_corrections(), "");
  network.strain_limit = 0.2;
  EXPECT_EQ(network.describe_step_corrections(), "edges stretched past 20% shortened to it");
  network.line_search = true;
  network.smoothing_iterations = 3;
  network.lift_out_of_body = true;
  network.refine_iterations = 2;
  network.refine_contact_rounds = 1;
  EXPECT_EQ(network.describe_step_corrections(),
            "line search from coasting, 3 Jacobi-PCG smoothing iteration(s), edges stretched "
            "past 20% shortened to it, free vertices inside the body lifted out, 2 Newton "
            "iteration(s) from its step (contacts refreshed, 1 round(s) at most)");
}

}  // namespace
}  // namespace hood_cloth
