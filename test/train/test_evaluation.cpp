// hood_eval's evaluation on a tiny trained model: the one-step ladder (coasting r = 1 by
// definition, Newton stopped after 1, 2, 3, 5 iterations closer to the optimum the more it
// iterates), timings, rollouts of every method, the JSON and the CSV.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../common/temp_dir.h"
#include "hood_cloth/train/evaluation.h"
#include "hood_cloth/train/trainer.h"

namespace hood_cloth {
namespace {

TEST(Evaluation, LadderTimingsRolloutsAndOutputs) {
  testing::TempDir dir;
  TrainConfig c = TrainConfig::parse(R"(
network: {latent_size: 16, mlp_hidden_layers: 1, schedule: "f,c0|d:c0,c1|u:f,c0"}
data: {garments: [cape]}
training:
  iterations: 6
  batch_size: 1
  warmup_iterations: 2
  threads: 1
  checkpoint_every: 1000
  log_every: 1000
  plot_every: 1000
evaluation: {garments: [cape], rollout_frames: 4, compare_frames: [1, 4], one_step_samples: 2}
)",
                                     "tiny");
  TrainOptions o;
  o.output_dir = dir.path().string();
  Trainer(c, o).run();
  std::ostringstream log;
  const EvalResult r = evaluate(c, dir.file("model.safetensors"), &log);
  ASSERT_FALSE(r.cases.empty());  // one per held-out motion
  for (const EvalCase& e : r.cases) {
    EXPECT_EQ(e.garment, "cape");
    EXPECT_FALSE(e.garment_held_out);  // trained on here
    std::map<std::string, OneStepStats> by;
    for (const OneStepStats& s : e.one_step) by[s.method] = s;
    for (const char* m : {"network", "coasting", "newton_1", "newton_2", "newton_3", "newton_5"}) {
      ASSERT_TRUE(by.count(m)) << m;
      EXPECT_EQ(by[m].samples, 2) << m;
      EXPECT_GE(by[m].median_ms, 0.0) << m;
      EXPECT_GE(by[m].rms_mm, 0.0) << m;
    }
    EXPECT_DOUBLE_EQ(by["coasting"].median_r, 1.0);
    EXPECT_GT(by["newton_1"].median_ms, 0.0);
    // More Newton iterations: closer to the optimum (each iteration decreases the energy).
    EXPECT_LE(by["newton_2"].median_r, by["newton_1"].median_r + 1e-9);
    EXPECT_LE(by["newton_5"].median_r, by["newton_2"].median_r + 1e-9);
    EXPECT_LT(by["newton_5"].median_r, 0.5);
    EXPECT_LE(by["newton_5"].rms_mm, by["coasting"].rms_mm);
    for (const RolloutStats& s : e.rollouts) {
      EXPECT_EQ(s.frames, 4) << s.method;
      if (s.method == "newton") {
        EXPECT_EQ(s.nonfinite_frames, 0);
      }
    }
  }
  EXPECT_NE(log.str().find("frame"), std::string::npos);  // the per-sample lines
  const nlohmann::json j = nlohmann::json::parse(eval_json(r));
  EXPECT_TRUE(j["cases"][0]["one_step"]["newton_3"].contains("median_ms"));
  const std::string csv = eval_one_step_csv(r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(1 + 6 * r.cases.size()));
  EXPECT_EQ(csv.rfind("garment,garment_held_out,motion,method,", 0), 0u);
  EXPECT_NE(eval_table(r).find("ms/step"), std::string::npos);
}

}  // namespace
}  // namespace hood_cloth
