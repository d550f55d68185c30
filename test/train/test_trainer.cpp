// Training configuration, training data (skinning, sequence step conventions), the trainer
// (loss falls, checkpoint and resume reproduce an uninterrupted run, outputs) and the PNG writer.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../common/temp_dir.h"
#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/model/model_file.h"
#include "hood_cloth/train/trainer.h"
#include "hood_cloth/train/training_data.h"

namespace hood_cloth {
namespace {

// A configuration that trains in seconds: the smallest garment, a tiny network.
TrainConfig tiny_config() {
  TrainConfig c = TrainConfig::parse(R"(
network: {latent_size: 16, mlp_hidden_layers: 1, schedule: "f,c0|d:c0,c1|u:f,c0"}
data: {garments: [cape]}
training:
  iterations: 40
  batch_size: 2
  warmup_iterations: 4
  learning_rate: 2.0e-3
  lr_decay_iterations: 1000
  threads: 1                    # no OpenMP workers: nothing busy-waits in the test process
  checkpoint_every: 1000
  log_every: 1000
  plot_every: 1000
  rollout: {increase_every: 1000, max_steps: 2}
  collision_weight: {ramp_start: 0, ramp_iterations: 1}
)",
                                     "tiny");
  return c;
}

// A log.csv row with its wall-time cell ("seconds", the 14th column) removed.
std::string without_seconds(const std::string& row) {
  std::vector<std::string> cells;
  std::stringstream ss(row);
  for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
  if (cells.size() > 13) cells.erase(cells.begin() + 13);
  std::string out;
  for (const std::string& c : cells) out += c + ",";
  return out;
}

TEST(TrainConfig, DefaultFileLoadsAndRoundTrips) {
  const TrainConfig c =
      TrainConfig::load(std::string(HOOD_SOURCE_DIR) + "/config/train/default.yaml");
  EXPECT_EQ(c.garments, (std::vector<std::string>{"skirt", "tube_top", "towel"}));
  EXPECT_EQ(c.eval.garments.front(), "cape");
  const TrainConfig again = TrainConfig::parse(c.to_yaml(), "again");
  EXPECT_EQ(again.to_yaml(), c.to_yaml());
  EXPECT_EQ(again.network.to_json(), c.network.to_json());
}

// Every recipe of config/train loads, and each shipped model under models/<recipe>/ was trained
// by that recipe as it reads today: the configuration stored in the weights file is the recipe's.
TEST(TrainConfig, EveryRecipeLoadsAndItsShippedModelWasTrainedByIt) {
  namespace fs = std::filesystem;
  int recipes = 0, models = 0;
  for (const auto& e : fs::directory_iterator(fs::path(HOOD_SOURCE_DIR) / "config" / "train")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    const TrainConfig recipe = TrainConfig::load(e.path().string());
    ++recipes;
    const fs::path weights =
        fs::path(HOOD_SOURCE_DIR) / "models" / e.path().stem() / "model.safetensors";
    if (!fs::exists(weights)) continue;
    const ModelData model = load_model(weights.string());
    ASSERT_TRUE(model.metadata.count("trainer.config")) << weights;
    const TrainConfig trained = TrainConfig::parse(model.metadata.at("trainer.config"), "model");
    EXPECT_EQ(trained.to_yaml(), recipe.to_yaml()) << weights;
    EXPECT_EQ(model.config.to_json(), recipe.network.to_json()) << weights;
    ++models;
  }
  EXPECT_GE(recipes, 5);
  EXPECT_GE(models, 15);
}

TEST(TrainConfig, JacobiStepFeatureTakesTheTrainingsPhysics) {
  const TrainConfig c = TrainConfig::parse(
      "network: {jacobi_step_feature: true}\nphysics: {thickness: 6.0e-4, gravity: 9.7}\n", "j");
  EXPECT_TRUE(c.network.jacobi_step_feature);
  EXPECT_EQ(c.network.feature_thickness, 6.0e-4);
  EXPECT_EQ(c.network.feature_gravity, 9.7);
  EXPECT_EQ(c.network.node_input_size(), 27);
  EXPECT_TRUE(TrainConfig::parse(c.to_yaml(), "again").network.jacobi_step_feature);
  EXPECT_FALSE(TrainConfig::load(std::string(HOOD_SOURCE_DIR) + "/config/train/default.yaml")
                   .network.jacobi_step_feature);
  EXPECT_TRUE(
      TrainConfig::load(std::string(HOOD_SOURCE_DIR) + "/config/train/small_relaxed_jacobi.yaml")
          .network.jacobi_step_feature);
}

TEST(TrainConfig, ErrorsNameTheFileAndKey) {
  const auto expect = [](const std::string& yaml, const std::string& fragment) {
    try {
      TrainConfig::parse(yaml, "bad.yaml");
      FAIL() << yaml;
    } catch (const TrainError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  };
  expect("training: {batchsize: 3}", "unknown key 'training.batchsize'");
  expect("nonsense: 1", "unknown key 'nonsense'");
  expect("training: {batch_size: many}", "'training.batch_size' has an invalid value");
  expect("training: {batch_size: 0}", "batch_size must be >= 1");
  expect("network: {schedule: \"f,c7\"}", "c7");
  expect("physics: {thickness: -1}", "thickness");
  expect("data: {garments: []}", "at least one garment");
  expect("evaluation: {compare_frames: [400]}", "compare_frames");
  expect("evaluation: {refine_iterations: [0]}", "refine_iterations: 0 is outside [1, 100]");
  expect("evaluation: {refine_iterations: [2, 2]}", "refine_iterations: 2 appears twice");
  expect("evaluation: {smoothing_iterations: [101]}",
         "smoothing_iterations: 101 is outside [1, 100]");
  expect("evaluation: {smoothing_iterations: [3, 3]}", "smoothing_iterations: 3 appears twice");
  expect("evaluation: {refine_contact_rounds: 101}",
         "refine_contact_rounds: 101 is outside [0, 100]");
  expect("evaluation: {strain_limit: 0}", "evaluation.strain_limit: 0 is outside (0, 10]");
  expect("network: [1, 2]", "'network' must be a map");
  expect("data: {rest_start_probability: 1.5}", "rest_start_probability must be in [0, 1]");
  expect("data: {moving_starts: false, rest_start_probability: 0.5}", "needs data.moving_starts");
  expect("data: {relaxed_start_probability: -0.1}", "relaxed_start_probability must be in [0, 1]");
  expect("data: {relaxed_trajectories: 0}", "relaxed_trajectories must be >= 1");
  expect("data: {relaxed_frames: 1}", "relaxed_frames must be >= 2");
  expect("data: {network_start_probability: 1.5}", "network_start_probability must be in [0, 1]");
  expect("data: {network_start_max_steps: 0}", "network_start_max_steps must be in [1, 1000]");
  expect("training: {loss_scale: gap}", "loss_scale must be energy or newton_gap, got 'gap'");
  expect("training: {loss_gap_floor: 0}", "loss_gap_floor must be > 0 J");
  expect("training: {loss_gap_floor: 0.01, loss_gap_ceiling: 0.001}",
         "loss_gap_ceiling must be 0 (none) or at least loss_gap_floor (0.01 J), got 0.001");
  expect("training: {loss_gap_ceiling: -1}", "loss_gap_ceiling must be 0 (none)");
  EXPECT_THROW(TrainConfig::load("/nonexistent/train.yaml"), TrainError);
}

// A variant configuration names its base and changes only what differs; the shipped variants
// are the default with another network.
TEST(TrainConfig, BaseFileIsReadFirstAndOverridden) {
  testing::TempDir dir;
  dir.write("base.yaml",
            "network: {latent_size: 48, num_coarse_levels: 1, schedule: \"f,c0|d:c0|u:f,c0\"}\n"
            "data: {garments: [cape, skirt], noise: 0.002}\ntraining: {batch_size: 3}\n");
  const std::string variant =
      dir.write("variants/v.yaml",
                "base: ../base.yaml\nnetwork: {latent_size: 24}\ndata: {garments: [towel]}\n");
  const TrainConfig c = TrainConfig::load(variant);
  EXPECT_EQ(c.network.latent_size, 24);       // overridden
  EXPECT_EQ(c.network.num_coarse_levels, 1);  // from the base
  EXPECT_EQ(c.network.schedule, "f,c0|d:c0|u:f,c0");
  EXPECT_EQ(c.garments, (std::vector<std::string>{"towel"}));  // a list replaces the base's
  EXPECT_DOUBLE_EQ(c.noise, 0.002);
  EXPECT_EQ(c.batch_size, 3);
  EXPECT_EQ(c.path, variant);

  const auto error = [](const std::string& path) {
    try {
      TrainConfig::load(path);
    } catch (const TrainError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "no TrainError for " << path;
    return std::string();
  };
  const std::string missing = dir.write("missing.yaml", "base: nowhere.yaml\n");
  EXPECT_NE(error(missing).find("nowhere.yaml: cannot open"), std::string::npos) << error(missing);
  const std::string loop = dir.write("loop.yaml", "base: loop.yaml\n");
  EXPECT_NE(error(loop).find("'base' chain deeper than 8 files"), std::string::npos) << error(loop);
  const std::string bad = dir.write("bad.yaml", "base: base.yaml\ntraining: {batch_size: 0}\n");
  EXPECT_NE(error(bad).find("batch_size must be >= 1"), std::string::npos) << error(bad);

  // The model sizes of each recipe differ from its default in the network alone.
  const auto bundled = [](const std::string& name) {
    return TrainConfig::load(std::string(HOOD_SOURCE_DIR) + "/config/train/" + name + ".yaml");
  };
  for (const auto& [name, base] :
       std::vector<std::pair<std::string, std::string>>{{"small", "default"},
                                                        {"single_level", "default"},
                                                        {"large", "default"},
                                                        {"single_level_relaxed", "default_relaxed"},
                                                        {"large_relaxed", "default_relaxed"}}) {
    const TrainConfig shipped = bundled(name);
    TrainConfig same = bundled(base);
    same.network = shipped.network;
    same.path = shipped.path;
    EXPECT_EQ(shipped.to_yaml(), same.to_yaml()) << name << ": only the network differs";
    EXPECT_NE(shipped.network.to_json(), bundled(base).network.to_json()) << name;
  }
  // The relaxed recipe trains the default network.
  EXPECT_EQ(bundled("default_relaxed").network.to_json(), bundled("default").network.to_json());
}

TEST(TrainConfig, CurriculumAndRamps) {
  RolloutSchedule r;
  EXPECT_EQ(r.steps_at(0), 1);
  EXPECT_EQ(r.steps_at(4999), 1);
  EXPECT_EQ(r.steps_at(5000), 2);
  EXPECT_EQ(r.steps_at(1000000), 5);
  CollisionRamp w;
  EXPECT_EQ(w.weight_at(0), 5e3);
  EXPECT_EQ(w.weight_at(50000), 5e3);
  EXPECT_DOUBLE_EQ(w.weight_at(100000), 0.5 * (5e3 + 5e5));
  EXPECT_EQ(w.weight_at(200000), 5e5);
}

TEST(TrainingData, SkinningReproducesTheRestPoseAndFollowsPins) {
  NetworkConfig net;
  const TrainingData data({"cape", "towel"}, net);
  ASSERT_EQ(data.garments().size(), 2u);
  // Motions start at rest: frame 0 skins to the rest mesh.
  const int motion = data.motion_indices(false).front();
  std::vector<Isometry> frames;
  data.frame_poses(motion, 0, &frames);
  for (const TrainingGarment& g : data.garments()) {
    for (int v = 0; v < g.rest.num_vertices(); ++v) {
      double sum = 0;
      for (int k = 0; k < g.skin_k; ++k) sum += g.skin_weight[v * g.skin_k + k];
      ASSERT_NEAR(sum, 1.0, 1e-12) << g.name;
    }
    Points skinned;
    data.skin(g, frames, &skinned);
    EXPECT_LT((skinned - g.rest.vertices).cwiseAbs().maxCoeff(), 1e-9) << g.name;
    EXPECT_FALSE(g.pinned.empty());
  }
  EXPECT_FALSE(data.garments()[0].external_frames);
  EXPECT_TRUE(data.garments()[1].external_frames);  // the towel follows the grippers
  // Later in the motion the cape's pins move rigidly with the chest.
  data.frame_poses(motion, 60, &frames);
  Points targets;
  data.pin_targets(data.garments()[0], frames, &targets);
  Points skinned;
  data.skin(data.garments()[0], frames, &skinned);
  for (int v : data.garments()[0].pinned) {
    EXPECT_LT((skinned.row(v) - targets.row(v)).norm(), 1e-12);
  }
  EXPECT_THROW(TrainingData({"poncho"}, net), TrainError);
}

TEST(Sequence, StepConventionsSettleThenStartAtRest) {
  NetworkConfig net;
  const TrainingData data({"cape"}, net);
  std::mt19937_64 rng(3);
  SequenceStart s;
  s.motion = data.motion_indices(false).front();
  s.frame = 40;
  s.noise = 0.003;
  PhysicsParams physics;
  Sequence seq(data, s, physics, 1.0 / 30, 1.0 / 3, rng);
  seq.prepare_step();
  EXPECT_DOUBLE_EQ(seq.dt(), 1.0 / 3);
  EXPECT_EQ(seq.x_prev(), seq.x_curr());  // settling: zero velocity
  const StepInputs in0 = seq.step_inputs();
  EXPECT_EQ(*in0.body.at_t, *in0.body.at_next);  // static body
  EXPECT_EQ(seq.skinned_acceleration().cwiseAbs().maxCoeff(), 0.0);
  Points moved = seq.x_curr();
  moved.array() += 0.001;
  seq.finish_step(moved);
  seq.prepare_step();
  EXPECT_DOUBLE_EQ(seq.dt(), 1.0 / 30);
  EXPECT_EQ(seq.x_prev(), seq.x_curr());  // step 1: the garment starts at rest
  const StepInputs in1 = seq.step_inputs();
  EXPECT_GT((*in1.body.at_next - *in1.body.at_t).cwiseAbs().maxCoeff(), 0.0);  // body moves
  const GarmentStepInput g = seq.graph_input();
  EXPECT_EQ(*g.body_prev, *g.body_curr);  // ... from rest
  seq.finish_step(seq.x_curr());
  seq.prepare_step();
  EXPECT_GT((seq.x_curr() - seq.x_prev()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(seq.step(), 2);

  SequenceStart bad = s;
  bad.settle = false;
  bad.frame = 0;  // a moving start needs the frame before
  EXPECT_THROW(Sequence(data, bad, physics, 1.0 / 30, 1.0 / 3, rng), TrainError);
}

// A start at frame 40 of `motion` that follows it from the first step, with 3 mm of noise shared
// by both frames.
SequenceStart moving_start(int motion) {
  SequenceStart s;
  s.motion = motion;
  s.frame = 40;
  s.settle = false;
  s.training_protocol = false;
  s.noise = 0.003;
  s.shared_noise = true;
  return s;
}

TEST(Sequence, MovingStartFollowsTheMotionWithTheSkinnedVelocity) {
  NetworkConfig net;
  const TrainingData data({"cape"}, net);
  const int motion = data.motion_indices(false).front();
  const SequenceStart s = moving_start(motion);
  PhysicsParams physics;
  std::mt19937_64 rng(5);
  Sequence seq(data, s, physics, 1.0 / 30, 1.0 / 3, rng);
  seq.prepare_step();
  EXPECT_DOUBLE_EQ(seq.dt(), 1.0 / 30);
  // The velocity is the skinned garment's between frames 39 and 40: the noise cancels.
  std::vector<Isometry> f39, f40, f41;
  data.frame_poses(motion, 39, &f39);
  data.frame_poses(motion, 40, &f40);
  data.frame_poses(motion, 41, &f41);
  const TrainingGarment& g = data.garments()[0];
  Points skin39, skin40;
  data.skin(g, f39, &skin39);
  data.skin(g, f40, &skin40);
  const Points velocity = seq.x_curr() - seq.x_prev();
  EXPECT_LT((velocity - (skin40 - skin39)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((seq.x_curr() - skin40).cwiseAbs().maxCoeff(), 1e-3);  // but positions are noisy
  EXPECT_GT((skin40 - skin39).cwiseAbs().maxCoeff(), 1e-4);        // and the motion moves
  // The body moves through frames 39, 40, 41 from the first step.
  Points body39, body40, body41;
  data.pose_body(f39, &body39);
  data.pose_body(f40, &body40);
  data.pose_body(f41, &body41);
  const GarmentStepInput in = seq.graph_input();
  EXPECT_EQ(*in.body_prev, body39);
  EXPECT_EQ(*in.body_curr, body40);
  EXPECT_EQ(*in.body_next, body41);
}

TEST(Sequence, RestStartReleasesTheGarmentWhileTheBodyMoves) {
  // As the node and hood_eval start: the skinned garment with zero velocity, the body moving.
  NetworkConfig net;
  const TrainingData data({"cape"}, net);
  const int motion = data.motion_indices(false).front();
  SequenceStart s = moving_start(motion);
  s.at_rest = true;
  PhysicsParams physics;
  std::mt19937_64 rng(5);
  Sequence seq(data, s, physics, 1.0 / 30, 1.0 / 3, rng);
  seq.prepare_step();
  EXPECT_EQ(seq.x_curr(), seq.x_prev());  // zero velocity, noise and all
  std::vector<Isometry> f39, f40;
  data.frame_poses(motion, 39, &f39);
  data.frame_poses(motion, 40, &f40);
  Points skin40, body39, body40;
  data.skin(data.garments()[0], f40, &skin40);
  EXPECT_GT((seq.x_curr() - skin40).cwiseAbs().maxCoeff(), 1e-3);  // noisy positions
  data.pose_body(f39, &body39);
  data.pose_body(f40, &body40);
  const GarmentStepInput in = seq.graph_input();
  EXPECT_EQ(*in.body_prev, body39);
  EXPECT_EQ(*in.body_curr, body40);
  EXPECT_GT((body40 - body39).cwiseAbs().maxCoeff(), 1e-4);  // the body moves

  SequenceStart bad = s;
  bad.training_protocol = true;
  bad.settle = true;
  EXPECT_THROW(Sequence(data, bad, physics, 1.0 / 30, 1.0 / 3, rng), TrainError);
}

TEST(Sequence, StartStateCanBeReplacedBeforeTheFirstStepOnly) {
  NetworkConfig net;
  const TrainingData data({"cape"}, net);
  const SequenceStart s = moving_start(data.motion_indices(false).front());
  PhysicsParams physics;
  std::mt19937_64 rng(5);
  Sequence seq(data, s, physics, 1.0 / 30, 1.0 / 3, rng);
  const Points x_prev = seq.x_curr().array() + 0.01;
  const Points x_curr = seq.x_curr().array() + 0.02;
  seq.set_start_state(x_prev, x_curr);
  seq.prepare_step();
  EXPECT_EQ(seq.x_prev(), x_prev);
  EXPECT_EQ(seq.x_curr(), x_curr);
  EXPECT_EQ(*seq.graph_input().x_curr, x_curr);
  EXPECT_THROW(seq.set_start_state(x_prev, x_curr), TrainError);  // prepared

  Sequence fresh(data, s, physics, 1.0 / 30, 1.0 / 3, rng);
  EXPECT_THROW(fresh.set_start_state(x_prev.topRows(3), x_curr), TrainError);
  Points nan = x_curr;
  nan(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fresh.set_start_state(x_prev, nan), TrainError);
}

// training.loss_gap_ceiling caps the Newton-gap divisor: above every gap it changes nothing (the
// same weights to the bit), at the floor it changes the training.
TEST(Trainer, TheGapCeilingCapsTheDivisor) {
  TrainConfig c = tiny_config();
  c.loss_scale = "newton_gap";
  c.batch_size = 1;
  const auto train = [&](double ceiling) {
    c.loss_gap_ceiling = ceiling;
    testing::TempDir dir;
    TrainOptions o;
    o.output_dir = dir.path().string();
    o.iterations = c.warmup_iterations + 4;
    const TrainResult r = Trainer(c, o).run();
    for (const LossRow& row : r.rows) EXPECT_TRUE(std::isfinite(row.total)) << ceiling;
    return load_model(dir.file("model.safetensors"));
  };
  const ModelData none = train(0), above = train(1e9), floor = train(c.loss_gap_floor);
  int differ = 0;
  for (const auto& [name, t] : none.parameters) {
    EXPECT_EQ(t.bytes, above.parameters.at(name).bytes) << name;
    differ += t.bytes != floor.parameters.at(name).bytes;
  }
  EXPECT_GT(differ, 0);
}

// Relaxed starts (Newton rollouts built at start-up) and the loss scaled by each step's Newton
// gap: the loss still falls, and a resumed run rebuilds the same starts, so it reproduces an
// uninterrupted one bit for bit.
TEST(Trainer, RelaxedStartsAndTheNewtonGapScaleTrainAndResumeExactly) {
  TrainConfig c = tiny_config();
  c.relaxed_start_probability = 1.0;
  c.relaxed_trajectories = 1;
  c.relaxed_frames = 4;
  c.loss_scale = "newton_gap";
  {
    testing::TempDir dir;
    std::ostringstream log;
    TrainOptions o;
    o.output_dir = dir.path().string();
    o.log = &log;
    Trainer t(c, o);
    EXPECT_NE(log.str().find("relaxed starts: 1 Newton rollouts"), std::string::npos) << log.str();
    for (int i = 0; i < c.warmup_iterations; ++i) t.iterate();
    const double before = t.validation_excess(6, 99);
    const TrainResult r = t.run();
    const double after = t.validation_excess(6, 99);
    EXPECT_LT(after, before) << "validation excess energy " << before << " J -> " << after << " J";
    for (const LossRow& row : r.rows) EXPECT_TRUE(std::isfinite(row.total));
  }
  testing::TempDir a, b;
  c.batch_size = 1;
  TrainOptions oa;
  oa.output_dir = a.path().string();
  oa.iterations = 7;
  Trainer(c, oa).run();
  TrainOptions ob;
  ob.output_dir = b.path().string();
  ob.iterations = 5;
  Trainer(c, ob).run();
  ob.iterations = 7;
  Trainer(c, ob).run();
  const ModelData ma = load_model(a.file("model.safetensors"));
  const ModelData mb = load_model(b.file("model.safetensors"));
  for (const auto& [name, t] : ma.parameters) {
    EXPECT_EQ(t.bytes, mb.parameters.at(name).bytes) << name;
  }
}

// Network starts: after the warm-up each iteration first advances its batch by the network for
// 1 to network_start_max_steps steps without gradient; the log says how many, and a resumed
// run draws the same counts, so it reproduces an uninterrupted one bit for bit.
TEST(Trainer, NetworkStartsAreLoggedAndResumeExactly) {
  TrainConfig c = tiny_config();
  c.network_start_probability = 1.0;
  c.network_start_max_steps = 3;
  c.batch_size = 1;
  testing::TempDir a, b;
  TrainOptions oa;
  oa.output_dir = a.path().string();
  oa.iterations = 7;
  const TrainResult ra = Trainer(c, oa).run();
  ASSERT_EQ(ra.rows.size(), 7u);
  for (const LossRow& row : ra.rows) {
    EXPECT_TRUE(std::isfinite(row.total)) << row.iteration;
    if (row.warmup) {
      EXPECT_EQ(row.lead_steps, 0) << row.iteration;
    } else {
      EXPECT_GE(row.lead_steps, 1) << row.iteration;
      EXPECT_LE(row.lead_steps, 3) << row.iteration;
    }
  }
  std::ifstream csv(a.file("log.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find(",lead_steps,skipped_updates"), std::string::npos) << header;
  EXPECT_EQ(ra.skipped_updates, 0);
  TrainOptions ob;
  ob.output_dir = b.path().string();
  ob.iterations = 5;
  Trainer(c, ob).run();
  // The resumed run reads a log written before the skipped_updates column (16 cells a row).
  {
    std::ifstream in(b.file("log.csv"));
    std::string old_log;
    for (std::string line; std::getline(in, line);) {
      old_log += line.substr(0, line.rfind(',')) + "\n";
    }
    in.close();
    std::ofstream(b.file("log.csv")) << old_log;
  }
  ob.iterations = 7;
  const TrainResult rb = Trainer(c, ob).run();
  ASSERT_EQ(rb.rows.size(), 2u);  // this run's: iterations 5 and 6
  std::ifstream csv_b(b.file("log.csv"));
  int lines = 0;
  for (std::string line; std::getline(csv_b, line); ++lines) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 16) << line;
    if (lines > 0) {
      EXPECT_EQ(line.substr(line.rfind(',')), ",0") << line;
    }
  }
  EXPECT_EQ(lines, 8);  // the header and all 7 iterations, the first 5 kept from the old log
  for (size_t i = 0; i < rb.rows.size(); ++i) {
    EXPECT_EQ(rb.rows[i].lead_steps, ra.rows[5 + i].lead_steps) << i;
  }
  const ModelData ma = load_model(a.file("model.safetensors"));
  const ModelData mb = load_model(b.file("model.safetensors"));
  for (const auto& [name, t] : ma.parameters) {
    EXPECT_EQ(t.bytes, mb.parameters.at(name).bytes) << name;
  }
}

TEST(Trainer, LossFallsOnATinyRun) {
  testing::TempDir dir;
  TrainConfig c = tiny_config();
  TrainOptions o;
  o.output_dir = dir.path().string();
  Trainer t(c, o);
  for (int i = 0; i < c.warmup_iterations; ++i) t.iterate();
  const double before = t.validation_excess(6, 99);
  const TrainResult r = t.run();
  const double after = t.validation_excess(6, 99);
  EXPECT_EQ(r.end_iteration, 40);
  EXPECT_LT(after, before) << "validation excess energy " << before << " J -> " << after << " J";
  // Well below the untrained network: at least half of its excess over coasting is gone.
  EXPECT_LT(after, 0.5 * before);
  for (const LossRow& row : r.rows) EXPECT_TRUE(std::isfinite(row.total));
  // Outputs: model (frozen normalisers), checkpoint, log, plot, config.
  const ModelData m = load_model(dir.file("model.safetensors"));
  EXPECT_TRUE(m.normalizers.frozen());
  EXPECT_EQ(m.metadata.at("trainer.iteration"), "40");
  std::ifstream csv(dir.file("log.csv"));
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 41);
  EXPECT_GT(std::filesystem::file_size(dir.file("loss.png")), 1000u);
  EXPECT_TRUE(std::filesystem::exists(dir.file("checkpoint.safetensors")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("config.yaml")));
}

TEST(Trainer, ResumeReproducesAnUninterruptedRun) {
  testing::TempDir a, b;
  TrainConfig c = tiny_config();
  c.rollout.increase_every = 5;  // cross a curriculum change: rollouts of 2 steps after it. 5
  c.batch_size = 1;
  TrainOptions oa;
  oa.output_dir = a.path().string();
  oa.iterations = 8;
  Trainer(c, oa).run();

  TrainOptions ob;
  ob.output_dir = b.path().string();
  ob.iterations = 5;
  Trainer(c, ob).run();
  ob.iterations = 8;
  Trainer resumed(c, ob);
  EXPECT_EQ(resumed.iteration(), 5);
  resumed.run();

  const ModelData ma = load_model(a.file("model.safetensors"));
  const ModelData mb = load_model(b.file("model.safetensors"));
  for (const auto& [name, t] : ma.parameters) {
    EXPECT_EQ(t.bytes, mb.parameters.at(name).bytes) << name;
  }
  std::ifstream la(a.file("log.csv")), lb(b.file("log.csv"));
  std::string sa, sb;
  int rows = 0;
  while (std::getline(la, sa) && std::getline(lb, sb)) {
    // Energies identical; only the wall-time column ("seconds") may differ.
    EXPECT_EQ(without_seconds(sa), without_seconds(sb));
    ++rows;
  }
  EXPECT_EQ(rows, 9);

  // A checkpoint of another network is refused.
  TrainConfig other = c;
  other.network.latent_size = 8;
  EXPECT_THROW(Trainer(other, ob), TrainError);
}

}  // namespace
}  // namespace hood_cloth

namespace hood_cloth {
namespace {

TEST(Trainer, ReportsEveryIterationAndStopsWhenAsked) {
  testing::TempDir dir;
  TrainConfig c = tiny_config();
  c.batch_size = 1;
  TrainOptions o;
  o.output_dir = dir.path().string();
  std::vector<std::int64_t> reported;
  o.on_iteration = [&](const LossRow& row, double rate) {
    reported.push_back(row.iteration);
    EXPECT_GE(rate, 0.0);
  };
  o.stop_requested = [&] { return reported.size() >= 5; };
  const TrainResult r = Trainer(c, o).run();
  EXPECT_EQ(reported, (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5}));  // polled after each report
  EXPECT_EQ(r.end_iteration, 6);
  // Stopped early, it still leaves a checkpoint to resume from and the model of that iteration.
  EXPECT_EQ(load_model(dir.file("model.safetensors")).metadata.at("trainer.iteration"), "6");
  EXPECT_TRUE(std::filesystem::exists(dir.file("checkpoint.safetensors")));
}

TEST(TrainingData, UsesTheGivenMotionsAndRejectsForeignOnes) {
  NetworkConfig net;
  JointMotion still;
  still.name = "still";
  still.held_out = true;
  const int joints = static_cast<int>(assets::make_mannequin().joints.size());
  still.joint_names.assign(joints, "j");
  still.times = {0.0, 1.0 / 30};
  still.positions.assign(2, Eigen::VectorXd::Zero(joints));
  still.root_poses.assign(2, assets::make_mannequin().rest_root);
  const TrainingData data({"cape"}, net, {}, {still});
  ASSERT_EQ(data.motions().size(), 1u);
  EXPECT_EQ(data.motion_indices(true), std::vector<int>{0});
  EXPECT_TRUE(data.motion_indices(false).empty());

  JointMotion arm = still;
  arm.positions.assign(2, Eigen::VectorXd::Zero(3));
  try {
    TrainingData({"cape"}, net, {}, {arm});
    FAIL() << "a 3-joint motion was accepted for the mannequin";
  } catch (const TrainError& e) {
    EXPECT_NE(std::string(e.what()).find("still"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
