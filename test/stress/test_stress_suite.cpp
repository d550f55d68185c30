// The short version of the stress suite (issue 7; seconds, in the test command): the suite's own
// code (run_stress, the hood_stress command) on a small cloth held by a moving hand beside a box
// body given as a mesh sequence, every condition of the full suite at a few frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "../common/grid_mesh.h"
#include "../common/random_model.h"
#include "../common/temp_dir.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/ros/scene_motion.h"
#include "hood_cloth/stress/stress_suite.h"

namespace hood_cloth::stress {
namespace {

int count_lines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.empty() ? 0 : 1;
  return n;
}

// A 9 x 9 cloth (2 cm spacing) pinned at its top corners to `hand`, hanging in the x-z plane at
// y = 0; a static 20 cm box body (a two-file mesh sequence at 1 frame/s, so the motion lasts 1 s)
// whose face is 1 cm behind the cloth; the hand swings 5 cm along x and back in that second.
struct SuiteScene {
  testing::TempDir dir;
  std::string scene;
  explicit SuiteScene(const std::string& solver = "newton") {
    TriMesh cloth = testing::grid_mesh(9, 9, 0.02);
    for (int v = 0; v < cloth.num_vertices(); ++v) {
      const double y = cloth.vertices(v, 1);
      cloth.vertices(v, 1) = 0.0;
      cloth.vertices(v, 2) = -y;
    }
    cloth.faces.col(1).swap(cloth.faces.col(2));  // normals towards -y, away from the box
    save_mesh(cloth, dir.file("cloth.obj"));
    TriMesh box = make_box(Vec3(0.2, 0.2, 0.2));
    box.vertices.col(0).array() += 0.08;
    box.vertices.col(1).array() += 0.11;
    box.vertices.col(2).array() -= 0.13;
    save_mesh(box, dir.file("box_0.obj"));
    save_mesh(box, dir.file("box_1.obj"));
    FrameMotion hand;
    hand.name = "hand_swing";
    hand.start_stamp = 100.0;
    hand.frame_names = {"hand"};
    hand.poses.resize(1);
    for (int i = 0; i <= 30; ++i) {
      const double t = i / 30.0;
      hand.times.push_back(t);
      Isometry pose = Isometry::Identity();
      pose.translation().x() = 0.05 * std::sin(M_PI * t);
      hand.poses[0].push_back(pose);
    }
    write_frame_motion_bag(dir.file("hand.bag"), hand, "world");
    save_model(testing::random_model(testing::small_network_config()), dir.file("m.safetensors"));
    scene = dir.write("scene.yaml",
                      "name: hand_cloth\n"
                      "body: {type: mesh_sequence, mesh_pattern: box_%d.obj, mesh_fps: 1}\n"
                      "frames:\n  - {name: hand}\n"
                      "frames_motion: hand.bag\n"
                      "garments:\n"
                      "  - name: cloth\n    mesh: cloth.obj\n"
                      "    pins: [{name: top, frame: hand, vertices: [0, 8]}]\n"
                      "solver: {type: " +
                          solver + ", weights: m.safetensors}\n");
  }
};

// Settles of 2 s (the full suite's): after the last teleport or jerk the cloth swings for more
// than 1 s, and a drift measured mid-swing would be its swing's energy.
StressOptions short_options() {
  StressOptions o;
  o.settle_frames = 60;
  o.event_every = 10;
  return o;
}

// The command on the suite's scene: Newton only, `conditions` for `frames` motion frames.
StressCommandOptions newton_command(const SuiteScene& s, std::vector<std::string> conditions,
                                    int frames) {
  StressCommandOptions o;
  o.cases = {s.scene};
  o.conditions = std::move(conditions);
  o.solvers = {"newton"};
  o.newton_frames = frames;
  o.suite = short_options();
  return o;
}

TEST(StressSuite, MaterialBoundsAreTheTrainingRangesAndBeyond) {
  const MaterialRange r;
  const Material scene{0.3, 20000, 50000, 1e-5};
  const Material same = bounded_material(scene, r, MaterialBound::kScene);
  EXPECT_EQ(same.mu, scene.mu);
  const Material half = bounded_material(scene, r, MaterialBound::kHalfMin);
  EXPECT_DOUBLE_EQ(half.area_density, 0.5 * r.area_density_min);
  EXPECT_DOUBLE_EQ(half.mu, 0.5 * r.mu_min);
  EXPECT_DOUBLE_EQ(half.lambda, 0.5 * r.lambda_min);
  EXPECT_DOUBLE_EQ(half.bending, 0.5 * r.bending_min);
  const Material twice = bounded_material(scene, r, MaterialBound::kDoubleMax);
  EXPECT_DOUBLE_EQ(twice.area_density, 2 * r.area_density_max);
  EXPECT_DOUBLE_EQ(twice.bending, 2 * r.bending_max);
  EXPECT_DOUBLE_EQ(bounded_material(scene, r, MaterialBound::kMax).lambda, r.lambda_max);
  EXPECT_DOUBLE_EQ(bounded_material(scene, r, MaterialBound::kMin).mu, r.mu_min);
}

TEST(StressSuite, TheMeshSequenceStartsWithItsFramesBag) {
  // The bag is stamped from 100 s; the sequence has no stamps: its time 0 is the bag's first pose.
  const SuiteScene s;
  const SceneModel model = SceneModel::build(SceneConfig::load(s.scene));
  SceneMotion motion(model);
  EXPECT_DOUBLE_EQ(motion.motion().times.back(), 1.0);
  BodyFrame f;
  motion.body_at(0.5, f);
  const int hand = model.frame_index("hand");
  ASSERT_GE(hand, 0);
  EXPECT_NEAR(f.frames[static_cast<size_t>(hand)].translation().x(), 0.05, 1e-9);
  EXPECT_EQ(f.body.rows(), model.body_rest.rows());
}

TEST(StressSuite, NewtonPassesEveryConditionOfTheSuite) {
  const SuiteScene s;
  const SceneModel model = SceneModel::build(SceneConfig::load(s.scene));
  SceneMotion motion(model);
  const StressOptions o = short_options();
  int ran = 0;
  for (const StressCondition& c : standard_conditions()) {
    ASSERT_TRUE(applies(c, model)) << c.name;  // a body and an external frame: all of them
    const std::vector<StressResult> results = run_stress(model, motion, c, 60, o);
    ASSERT_EQ(results.size(), 1u);
    const StressResult& r = results[0];
    ++ran;
    EXPECT_EQ(r.condition, c.name);
    EXPECT_EQ(r.solver, "newton");
    // Whole loops of the 1 s motion: 60 frames at dt 1/30 and 1x, other counts elsewhere.
    const double step = c.speed * (c.dt > 0 ? c.dt : 1.0 / 30.0);
    EXPECT_EQ(r.motion_frames,
              static_cast<int>(std::ceil(std::ceil(60 * step - 1e-9) / step - 1e-9)))
        << c.name;
    EXPECT_EQ(r.steps, r.motion_frames + 2 * o.settle_frames) << c.name;
    EXPECT_EQ(r.nan_frames, 0) << c.name;
    EXPECT_EQ(r.first_nan_frame, -1) << c.name;
    // The last settle comes to rest: no vertex faster than 5 cm/s, whose kinetic energy is that
    // of a 0.13 mm rise (a fold held by friction may still creep at 2 cm/s).
    ASSERT_TRUE(std::isfinite(r.energy_drift)) << c.name;
    EXPECT_LT(r.end_speed, 0.05) << c.name;
    if (c.teleport != 0 || c.jerk != 0) {
      // The events whip the cloth against the box, and it may come to rest in another
      // equilibrium, a fold held by the box's friction (which one is chaotic: a last-bit change
      // in an earlier step picks another). Its energy is then that rest state's, at most the
      // cloth's weight lifted to its pins (the 16 cm cloth's centre of mass hangs 8 cm below
      // them); an energy gain of the integrator would stay far above that.
      EXPECT_LT(r.drift_mm, 80.0) << c.name;
      // A 0.5 m teleport or a 0.25 m jerk in one step (7.5 to 15 m/s) yanks the cloth by its
      // pins and may whip it into the box (the contacts are found at the step's start): the
      // bar is that it comes back within a few frames, every time.
      EXPECT_EQ(r.events, (r.motion_frames - 1) / o.event_every) << c.name;
      EXPECT_EQ(r.unrecovered_events, 0) << c.name;
      EXPECT_GE(r.max_recover_frames, 0) << c.name;
      EXPECT_LE(r.max_recover_frames, 5) << c.name;
      EXPECT_LE(r.guard_frames, r.events) << c.name;
      EXPECT_LT(r.max_edge_strain, 1.0) << c.name;
      // Too fast for one implicit step: Newton solves the yanks in substeps.
      EXPECT_GT(r.substep_steps, 0) << c.name;
    } else {
      // Settled again, the cloth holds at most the energy of 1 mm of its weight's rise more than
      // before (implicit Euler loses energy; the pins' work on it must have been dissipated).
      EXPECT_LT(r.drift_mm, 1.0) << c.name;
      EXPECT_EQ(r.events, 0) << c.name;
      EXPECT_EQ(r.max_recover_frames, -1) << c.name;
      EXPECT_EQ(r.guard_frames, 0) << c.name;
      EXPECT_LT(r.max_edge_strain, 0.2) << c.name;
      EXPECT_LT(r.max_penetration, 2e-3) << c.name;
    }
    EXPECT_GE(r.max_strain_step, 1) << c.name;
    EXPECT_LE(r.max_strain_step, r.steps) << c.name;
    // Newton's adaptive substeps and pin lifts are counted (the hand holds the pins outside the
    // box, so none is lifted).
    EXPECT_GE(r.substep_steps, 0) << c.name;
    EXPECT_LE(r.substep_steps, r.steps) << c.name;
    EXPECT_EQ(r.pin_lift_steps, 0) << c.name;
    std::printf(
        "%-15s %3d frames  strain %5.1f%%  pen %.2f mm  drift %+.3f mm  end %.4f m/s  recover %d"
        "  substeps %d\n",
        c.name.c_str(), r.motion_frames, 100 * r.max_edge_strain, 1e3 * r.max_penetration,
        r.drift_mm, r.end_speed, r.max_recover_frames, r.substep_steps);
  }
  EXPECT_EQ(ran, 11);
}

TEST(StressSuite, ABrokenNetworkIsCountedNotHidden) {
  // A random network: whatever it does, the tally must add up, and the guard's count must cover
  // every frame the node would not have published.
  const SuiteScene s("network");
  const SceneModel model = SceneModel::build(SceneConfig::load(s.scene));
  SceneMotion motion(model);
  for (const StressCondition& c : standard_conditions()) {
    if (c.name != "speed_4x" && c.name != "teleport_0.5m") continue;
    const StressResult r = run_stress(model, motion, c, 30, short_options()).at(0);
    EXPECT_EQ(r.solver, "network");
    EXPECT_GE(r.guard_frames, r.nan_frames) << c.name;
    if (r.nan_frames > 0) {
      EXPECT_EQ(r.first_nan_frame, r.steps - r.nan_frames + 1) << c.name;
      EXPECT_TRUE(std::isnan(r.energy_drift)) << c.name;
    } else {
      EXPECT_EQ(r.first_nan_frame, -1) << c.name;
      EXPECT_TRUE(std::isfinite(r.energy_drift)) << c.name;
    }
    EXPECT_GT(r.seconds, 0) << c.name;
    EXPECT_GT(r.median_ms, 0) << c.name;
  }
}

// --solvers network,network+ls,network+limit+lift: the same network alone, with its step
// line-searched from coasting (the scene key solver.line_search), and with its edges' stretch
// limited and the free vertices it leaves inside the body lifted out (solver.strain_limit,
// solver.lift_out_of_body), each under its own label and in a table of its own beside the plain
// network.
TEST(StressSuite, TheNetworkVariantsRunBesideThePlainOne) {
  const SuiteScene s("network");
  StressCommandOptions o;
  o.cases = {s.scene};
  o.conditions = {"speed_4x"};
  o.solvers = {"network", "network+ls", "network+limit+lift"};
  o.frames = 30;
  o.suite = short_options();
  o.output = s.dir.file("out/stress");
  ASSERT_EQ(run_stress_command(o), 0);
  std::vector<StressResult> results;
  {
    std::ifstream lines(o.output + ".jsonl");
    for (std::string line; std::getline(lines, line);) results.push_back(parse_result_line(line));
  }
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(results[0].solver, "network");
  EXPECT_EQ(results[1].solver, "network+ls");
  EXPECT_EQ(results[2].solver, "network+limit+lift");
  EXPECT_EQ(results[0].free_lift_steps, 0);
  EXPECT_EQ(results[1].free_lift_steps, 0);
  EXPECT_GE(results[2].free_lift_steps, 0);
  EXPECT_LE(results[2].free_lift_steps, results[2].steps);
  for (const StressResult& r : results) {
    EXPECT_EQ(r.steps, results[0].steps) << r.solver;
    EXPECT_GE(r.guard_frames, r.nan_frames) << r.solver;
    std::printf("%-12s strain %.1f%%  pen %.2f mm  guard %d  NaN %d  %.2f ms\n", r.solver.c_str(),
                100 * r.max_edge_strain, 1e3 * r.max_penetration, r.guard_frames, r.nan_frames,
                r.median_ms);
  }
  // The search never leaves a finite coasting start for a non-finite step, nor ends above it.
  EXPECT_EQ(results[1].nan_frames, 0);
  std::ifstream md_file(o.output + ".md");
  const std::string md((std::istreambuf_iterator<char>(md_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("| network+ls: NaN |"), std::string::npos) << md;
  EXPECT_NE(md.find("| network+limit+lift: NaN |"), std::string::npos) << md;
  // The strain limit holds the corrected run's edges near 20% (its 50 sweeps a step are a cap,
  // not a guarantee) where the plain one stretched them far more.
  EXPECT_GT(results[0].max_edge_stretch, 0.5);
  EXPECT_LT(results[2].max_edge_stretch, 0.22);
  EXPECT_NE(md.find(fmt::format("| cloth | speed_4x | {} | {} |", results[1].motion_frames,
                                results[0].guard_frames)),
            std::string::npos)
      << md;
  // Each line names the model, and so does the Markdown report.
  for (const StressResult& r : results) {
    EXPECT_EQ(r.model, "models/default/model.safetensors");  // the command's default
  }
  EXPECT_EQ(md.rfind("Network: `" + results[0].model + "`.\n\n| garment |", 0), 0u) << md;
  // Again: the runs are in the results file, none runs twice.
  ASSERT_EQ(run_stress_command(o), 0);
  EXPECT_EQ(count_lines(o.output + ".jsonl"), 3);
  // Another model under the same prefix would be taken for this one: refused, both named.
  save_model(testing::random_model(testing::small_network_config()),
             s.dir.file("other.safetensors"));
  o.weights = s.dir.file("other.safetensors");
  try {
    run_stress_command(o);
    FAIL() << "another model's runs were resumed from this one's results";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("models/default/model.safetensors"), std::string::npos) << what;
    EXPECT_NE(what.find("other.safetensors"), std::string::npos) << what;
    EXPECT_NE(what.find("another --output"), std::string::npos) << what;
  }
  EXPECT_EQ(count_lines(o.output + ".jsonl"), 3);
}

TEST(StressSuite, ConditionsThatDoNotApplyAreRefused) {
  const SuiteScene s;
  SceneConfig config = SceneConfig::load(s.scene);
  const SceneModel with_body = SceneModel::build(config);
  config.body.type = "none";
  const SceneModel no_body = SceneModel::build(config);
  StressCondition teleport;
  teleport.name = "teleport";
  teleport.teleport = 0.5;
  EXPECT_TRUE(applies(teleport, with_body));
  EXPECT_FALSE(applies(teleport, no_body));
  SceneMotion motion(no_body);
  try {
    run_stress(no_body, motion, teleport, 30, short_options());
    FAIL() << "a teleport without a body ran";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs a body"), std::string::npos) << e.what();
  }
  StressCondition c;
  c.name = "fast";
  c.speed = 0;
  SceneMotion body_motion(with_body);
  EXPECT_THROW(run_stress(with_body, body_motion, c, 30, short_options()), Error);
}

TEST(StressSuite, ResultLinesRoundTripWithNaN) {
  StressResult r;
  r.scene = "s";
  r.motion = "m";
  r.garment = "g";
  r.condition = "speed_2x";
  r.solver = "network";
  r.vertices = 81;
  r.requested_frames = 10000;
  r.dt = 1.0 / 30;
  r.speed = 2;
  r.motion_frames = 10080;
  r.steps = 10200;
  r.nan_frames = 17;
  r.first_nan_frame = 10184;
  r.guard_frames = 40;
  r.max_edge_strain = 0.25;
  r.max_penetration = 1e-3;
  r.energy_start = -1.5;
  r.energy_end = r.energy_drift = r.drift_mm = std::nan("");
  r.events = 3;
  r.max_recover_frames = 4;
  r.unrecovered_events = 1;
  r.end_speed = 0.004;
  r.median_ms = 12.5;
  r.blas_threads = 1;
  r.max_strain_step = 77;
  r.substep_steps = 5;
  r.pin_lift_steps = 0;
  r.free_lift_steps = 12;
  r.weight = 0.98;
  r.model = "models/default/model.safetensors";
  const StressResult back = parse_result_line(result_line(r));
  EXPECT_EQ(result_line(back), result_line(r));
  EXPECT_TRUE(std::isnan(back.energy_drift));
  EXPECT_DOUBLE_EQ(back.end_speed, 0.004);
  EXPECT_EQ(back.blas_threads, 1);
  EXPECT_EQ(back.max_strain_step, 77);
  EXPECT_EQ(back.substep_steps, 5);
  EXPECT_EQ(back.pin_lift_steps, 0);
  EXPECT_EQ(back.free_lift_steps, 12);
  EXPECT_DOUBLE_EQ(back.weight, 0.98);
  EXPECT_EQ(back.model, "models/default/model.safetensors");
  // A results file written before end_speed and the BLAS threads were recorded still resumes,
  // with NaN and -1 (unknown) there.
  nlohmann::json old_line = nlohmann::json::parse(result_line(r));
  old_line.erase("end_speed_m_s");
  old_line.erase("blas_threads");
  old_line.erase("max_strain_step");
  old_line.erase("substep_steps");
  old_line.erase("weight_n");
  old_line.erase("free_lift_steps");
  old_line.erase("model");
  EXPECT_TRUE(std::isnan(parse_result_line(old_line.dump()).end_speed));
  EXPECT_EQ(parse_result_line(old_line.dump()).blas_threads, -1);
  EXPECT_EQ(parse_result_line(old_line.dump()).max_strain_step, -1);
  EXPECT_EQ(parse_result_line(old_line.dump()).substep_steps, -1);
  EXPECT_EQ(parse_result_line(old_line.dump()).free_lift_steps, -1);
  EXPECT_EQ(parse_result_line(old_line.dump()).model, "");
  // Its weight from its drift in J and in mm, when there is one.
  old_line["energy_drift_j"] = 0.049;
  old_line["energy_drift_mm"] = 50.0;
  EXPECT_NEAR(parse_result_line(old_line.dump()).weight, 0.98, 1e-12);
  old_line["energy_drift_mm"] = nullptr;
  EXPECT_TRUE(std::isnan(parse_result_line(old_line.dump()).weight));
  EXPECT_EQ(back.first_nan_frame, 10184);
  EXPECT_THROW(parse_result_line("{\"scene\": 1}"), Error);
  EXPECT_THROW(parse_result_line("not json"), Error);
}

TEST(StressSuite, TheCommandResumesFromItsResultsFile) {
  const SuiteScene s;
  StressCommandOptions o = newton_command(s, {"speed_1x", "jerk_0.25m"}, 30);
  o.output = s.dir.file("out/stress");
  o.steps_csv_dir = s.dir.file("out/steps");
  ASSERT_EQ(run_stress_command(o), 0);
  EXPECT_EQ(count_lines(o.output + ".jsonl"), 2);
  EXPECT_EQ(count_lines(o.output + ".csv"), 3);
  // --steps-csv: each run's steps CSV, a header and a row per step (settles included).
  {
    std::ifstream lines(o.output + ".jsonl");
    for (std::string line; std::getline(lines, line);) {
      const StressResult r = parse_result_line(line);
      const std::string steps = o.steps_csv_dir + "/" + r.scene + "_" + r.motion + "_" +
                                r.condition + "_newton.steps.csv";
      ASSERT_TRUE(std::filesystem::exists(steps)) << steps;
      EXPECT_FALSE(std::filesystem::exists(steps + ".partial")) << steps;
      EXPECT_EQ(count_lines(steps), 1 + r.steps) << steps;
    }
  }
  const auto stamp = std::filesystem::last_write_time(o.output + ".jsonl");
  // Again: both runs are in the results file, nothing runs, the reports are rewritten.
  std::filesystem::remove(o.output + ".csv");
  ASSERT_EQ(run_stress_command(o), 0);
  EXPECT_EQ(count_lines(o.output + ".jsonl"), 2);
  EXPECT_EQ(std::filesystem::last_write_time(o.output + ".jsonl"), stamp);
  EXPECT_EQ(count_lines(o.output + ".csv"), 3);
  // Report only, from a results file with a line added by another process.
  std::ifstream first(o.output + ".jsonl");
  std::string line;
  std::getline(first, line);
  StressResult other = parse_result_line(line);
  other.condition = "speed_2x";
  std::ofstream(o.output + ".jsonl", std::ios::app) << result_line(other) << "\n";
  o.report_only = true;
  o.cases = {"no_such_scene.yaml"};  // not read
  ASSERT_EQ(run_stress_command(o), 0);
  EXPECT_EQ(count_lines(o.output + ".csv"), 4);
  std::ifstream txt(o.output + ".txt");
  const std::string table((std::istreambuf_iterator<char>(txt)), std::istreambuf_iterator<char>());
  EXPECT_NE(table.find("jerk_0.25m"), std::string::npos) << table;
  // Newton runs only: the long network table is its head alone, then three Newton rows.
  EXPECT_EQ(count_lines(o.output + ".md"), 2 + 2 + 3);
  // A damaged results file names itself and the line.
  std::ofstream(o.output + ".jsonl", std::ios::app) << "{broken\n";
  try {
    run_stress_command(o);
    FAIL() << "a damaged results file was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("stress.jsonl:4"), std::string::npos) << e.what();
  }
}

// --steps-csv and --bag: per run, a steps CSV (header and a row per step) and a garment bag (a
// message per step, stamped one step apart from the motion's start), under file-name-safe names.
TEST(StressSuite, EachRunGetsItsStepsCsvAndBag) {
  const SuiteScene s;
  StressCommandOptions o = newton_command(s, {"dt_1/15"}, 15);
  o.steps_csv_dir = s.dir.file("steps");
  o.bag_dir = s.dir.file("bags");
  ASSERT_EQ(run_stress_command(o), 0);
  const int steps = 2 * o.suite.settle_frames + 15;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(o.steps_csv_dir)) {
    ++files;
    const std::string name = entry.path().filename().string();
    EXPECT_NE(name.find("_dt_1-15_newton.steps.csv"), std::string::npos) << name;
    EXPECT_EQ(count_lines(entry.path().string()), 1 + steps) << name;
  }
  EXPECT_EQ(files, 1);
  files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(o.bag_dir)) {
    ++files;
    const std::string name = entry.path().filename().string();
    EXPECT_NE(name.find("_dt_1-15_newton.bag"), std::string::npos) << name;
    const std::vector<GarmentBagFrame> frames = read_garment_bag(entry.path().string());
    ASSERT_EQ(static_cast<int>(frames.size()), steps) << name;
    EXPECT_EQ(frames[0].garment, "cloth");
    EXPECT_EQ(frames[0].vertices.rows(), 81);
    EXPECT_NEAR(frames[1].stamp - frames[0].stamp, 1.0 / 15.0, 1e-6);
    EXPECT_NEAR(frames[0].stamp, 100.0 + 1.0 / 15.0, 1e-6);  // the hand bag's start + one step
  }
  EXPECT_EQ(files, 1);
}

TEST(StressSuite, TheMarkdownTablesPairEachNewtonRunWithTheNetworksOnTheSameFrames) {
  StressResult net;
  net.scene = "skirt_scene";
  net.motion = "walk";
  net.garment = "skirt";
  net.condition = "teleport_0.5m";
  net.solver = "network";
  net.requested_frames = 10000;
  net.motion_frames = 10080;
  net.guard_frames = 9991;
  net.max_edge_strain = 30.422;
  net.max_penetration = 0.05;
  net.drift_mm = 1.7e5;
  net.events = 67;
  net.max_recover_frames = 8;
  net.unrecovered_events = 34;
  net.energy_start = 1.5;  // J, with a 1 N garment: 500 mm and 1 m over Newton's rest
  net.energy_end = 2.0;
  net.weight = 1.0;
  StressResult newton = net;
  newton.energy_start = 1.0;  // the rest state of the condition
  newton.energy_end = 0.9997;
  newton.solver = "newton";
  newton.requested_frames = 1;
  newton.motion_frames = 360;
  newton.guard_frames = 0;
  newton.max_edge_strain = 0.095;
  newton.max_penetration = 0.0;
  newton.drift_mm = -0.3;
  newton.unrecovered_events = 0;
  newton.max_recover_frames = 2;
  newton.median_ms = 215.4;
  StressResult towel = newton;  // no body: no penetration; no network run on its frames
  towel.scene = towel.garment = "towel";
  towel.condition = "speed_1x";
  towel.events = 0;
  towel.max_penetration = std::numeric_limits<double>::quiet_NaN();
  // Newton's runs in the suite's order of conditions, whatever the order of the results.
  const std::string md = stress_markdown({towel, newton, net});
  EXPECT_NE(md.find("| skirt | teleport_0.5m | 10080 | 0 | 9991 | 3042.2% | 50.0 | 1.7e+05 | "
                    "1000.0 | 8 (34 of 67 not) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| skirt | teleport_0.5m | 360 | - | - | - | - | - | 0 | 9.5% | 0.0 | -0.3 | "
                    "2 | 215 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| towel | speed_1x | 360 | - | - | - | - | - | 0 | 9.5% | - | -0.3 | - | "
                    "215 |"),
            std::string::npos)
      << md;
  net.requested_frames = 1;  // now on Newton's frames: beside it, and out of the long table
  net.motion_frames = 360;
  const std::string paired = stress_markdown({newton, net});
  EXPECT_NE(paired.find("| skirt | teleport_0.5m | 360 | 9991 | 3042.2% | 50.0 | 1.7e+05 | 8 (34 "
                        "of 67 not) | 0 | 9.5% |"),
            std::string::npos)
      << paired;
  EXPECT_EQ(paired.find("| 10080 |"), std::string::npos) << paired;
  EXPECT_EQ(paired.find("network+ls"), std::string::npos) << paired;  // no third table
  // A line-searched run: the third table, beside the network's run of its frames.
  StressResult searched = net;
  searched.solver = "network+ls";
  searched.guard_frames = 12;
  searched.max_edge_strain = 0.5;
  searched.max_penetration = 0.004;
  searched.drift_mm = 20.0;
  searched.median_ms = 3.31;
  searched.energy_start = 1.01;
  searched.energy_end = 1.2;
  const std::string third = stress_markdown({newton, net, searched});
  EXPECT_NE(third.find("| skirt | teleport_0.5m | 360 | 9991 | 3042.2% | 50.0 | 500.0 / 1000.0 | 0 "
                       "| 12 | 50.0% | 4.0 | 10.0 / 200.0 | 8 (34 of 67 not) | 3.3 |"),
            std::string::npos)
      << third;
  // With no Newton run of the condition there is no rest state to measure from.
  EXPECT_NE(stress_markdown({net, searched}).find("| - / - | 0 | 12 | 50.0% | 4.0 | - / - |"),
            std::string::npos);
}

TEST(StressSuite, TheCommandNamesUnknownConditionsAndSolvers) {
  StressCommandOptions o;
  o.conditions = {"speed_3x"};
  try {
    run_stress_command(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown condition 'speed_3x'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("speed_4x"), std::string::npos) << e.what();
  }
  o.conditions.clear();
  o.solvers = {"network+lft"};
  try {
    run_stress_command(o);
    FAIL() << "an unknown solver ran";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown solver 'network+lft' (network, network+ls, "
                                         "network+limit, network+lift, network+ls+limit, "
                                         "network+ls+lift, network+limit+lift, "
                                         "network+ls+limit+lift, newton)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth::stress
