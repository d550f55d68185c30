// hood_eval's evaluation on a tiny trained model: the one-step ladder (coasting r = 1 by
// definition, Newton stopped after 1, 2, 3, 5 iterations closer to the optimum the more it
// iterates), timings, rollouts of every method, the JSON and the CSV.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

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
evaluation:
  garments: [cape]
  rollout_frames: 4
  compare_frames: [1, 4]
  one_step_samples: 2
  refine_iterations: [1, 3]
  smoothing_iterations: [2]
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
    for (const char* m :
         {"network", "network_line_search", "network_lifted", "network_limited_lifted", "coasting",
          "jacobi", "newton_1", "newton_2", "newton_3", "newton_5", "network_newton_1",
          "network_newton_3", "network_ls_pcg_2", "pcg_2"}) {
      ASSERT_TRUE(by.count(m)) << m;
      EXPECT_EQ(by[m].samples, 2) << m;
      EXPECT_GE(by[m].median_ms, 0.0) << m;
      EXPECT_GE(by[m].rms_mm, 0.0) << m;
    }
    EXPECT_DOUBLE_EQ(by["coasting"].median_r, 1.0);
    EXPECT_GT(by["newton_1"].median_ms, 0.0);
    // The solver's work per step: counted for the Newton methods only.
    for (const char* m : {"network", "coasting", "jacobi"}) {
      EXPECT_TRUE(std::isnan(by[m].mean_iterations)) << m;
    }
    // The Jacobi step moves the garment: not the coasting state (its RMS distance to x* differs).
    EXPECT_NE(by["jacobi"].rms_mm, by["coasting"].rms_mm);
    for (double jr : by["jacobi"].sample_r) EXPECT_TRUE(std::isfinite(jr));
    for (const auto& [m, cap] : std::vector<std::pair<std::string, int>>{
             {"newton_1", 1}, {"newton_3", 3}, {"network_newton_1", 1}, {"network_newton_3", 3}}) {
      const OneStepStats& n = by[m];
      EXPECT_LE(n.mean_iterations, cap) << m;
      EXPECT_GE(n.mean_factorizations, n.mean_iterations) << m;
      EXPECT_LE(n.mean_projected_iterations, n.mean_iterations) << m;
      EXPECT_GE(n.mean_line_search_trials, n.mean_iterations) << m;
    }
    EXPECT_GT(by["newton_1"].mean_factorizations, 0.0);
    // More Newton iterations: closer to the optimum (each iteration decreases the energy).
    EXPECT_LE(by["newton_2"].median_r, by["newton_1"].median_r + 1e-9);
    EXPECT_LE(by["newton_5"].median_r, by["newton_2"].median_r + 1e-9);
    EXPECT_LT(by["newton_5"].median_r, 0.5);
    EXPECT_LE(by["newton_5"].rms_mm, by["coasting"].rms_mm);
    // A Newton iteration from the network's step never raises its energy (line search).
    const std::vector<double>& net_r = by["network"].sample_r;
    const std::vector<double>& refined_r = by["network_newton_1"].sample_r;
    ASSERT_EQ(refined_r.size(), net_r.size());
    for (size_t i = 0; i < net_r.size(); ++i) EXPECT_LE(refined_r[i], net_r[i] + 1e-9) << i;
    // The line search from coasting ends at or below both the network's step and coasting.
    const std::vector<double>& searched_r = by["network_line_search"].sample_r;
    ASSERT_EQ(searched_r.size(), net_r.size());
    for (size_t i = 0; i < net_r.size(); ++i) {
      EXPECT_LE(searched_r[i], std::min(net_r[i], 1.0) + 1e-9) << i;
    }
    // The smoothing iterations never raise the energy of their start: the line-searched step,
    // or coasting (r = 1).
    const std::vector<double>& smoothed_r = by["network_ls_pcg_2"].sample_r;
    const std::vector<double>& pcg_r = by["pcg_2"].sample_r;
    ASSERT_EQ(smoothed_r.size(), net_r.size());
    ASSERT_EQ(pcg_r.size(), net_r.size());
    for (size_t i = 0; i < net_r.size(); ++i) {
      EXPECT_LE(smoothed_r[i], searched_r[i] + 1e-9) << i;
      EXPECT_LE(pcg_r[i], 1.0 + 1e-9) << i;
    }
    // Nor do two more (the same line search from a better start).
    const std::vector<double>& refined3_r = by["network_newton_3"].sample_r;
    ASSERT_EQ(refined3_r.size(), net_r.size());
    for (size_t i = 0; i < net_r.size(); ++i) EXPECT_LE(refined3_r[i], refined_r[i] + 1e-9) << i;
    std::set<std::string> rollouts;
    for (const RolloutStats& s : e.rollouts) rollouts.insert(s.method);
    EXPECT_EQ(rollouts,
              (std::set<std::string>{"network", "network_line_search", "network_lifted",
                                     "network_limited_lifted", "coasting", "newton_1", "newton_2",
                                     "newton_3", "newton_5", "network_newton_1", "network_newton_3",
                                     "network_ls_pcg_2", "pcg_2", "newton"}));
    for (const RolloutStats& s : e.rollouts) {
      EXPECT_EQ(s.frames, 4) << s.method;
      // The worst frame holds at least the mean share of vertices inside, at most all of them.
      EXPECT_GE(s.max_inside_share, s.inside_share) << s.method;
      EXPECT_LE(s.max_inside_share, 1.0) << s.method;
      if (s.method == "newton") {
        EXPECT_EQ(s.nonfinite_frames, 0);
      }
    }
  }
  EXPECT_NE(log.str().find("frame"), std::string::npos);  // the per-sample lines
  const nlohmann::json j = nlohmann::json::parse(eval_json(r));
  EXPECT_TRUE(j["cases"][0]["one_step"]["newton_3"].contains("median_ms"));
  EXPECT_TRUE(j["cases"][0]["rollout"]["network_newton_3"].contains("max_inside_share"));
  EXPECT_EQ(j["blas"]["library"], blas_runtime().library);  // what the run's Newton ran on
  EXPECT_NE(log.str().find("[hood_eval] BLAS: "), std::string::npos);
  const std::string csv = eval_one_step_csv(r);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(1 + 14 * r.cases.size()));
  EXPECT_EQ(csv.rfind("garment,garment_held_out,motion,method,", 0), 0u);
  EXPECT_NE(eval_table(r).find("ms/step"), std::string::npos);
  // Every sample with an r also has its energy at stake, and the split counts them all.
  for (const EvalCase& e : r.cases) {
    for (const OneStepStats& s : e.one_step) {
      EXPECT_EQ(s.sample_r.size(), static_cast<size_t>(s.samples)) << s.method;
      EXPECT_EQ(s.sample_gap_j.size(), s.sample_r.size()) << s.method;
      for (double gap : s.sample_gap_j) EXPECT_GT(gap, 0.0) << s.method;
    }
  }
  for (const EnergySplit& e : energy_split(r)) {
    EXPECT_EQ(e.low_samples + e.high_samples, static_cast<int>(2 * r.cases.size())) << e.method;
    if (e.method == "coasting") {
      if (e.low_samples > 0) {
        EXPECT_DOUBLE_EQ(e.low_median_r, 1.0);
      }
      EXPECT_DOUBLE_EQ(e.high_median_r, 1.0);
    }
  }
  EXPECT_EQ(j["energy_split"].size(), energy_split(r).size());
  EXPECT_NE(eval_table(r).find("median energy at stake"), std::string::npos);

  // One held-out motion by name, with the refreshed refinement among the rollouts only.
  TrainConfig one = c;
  one.eval.motions = {r.cases.back().motion};
  one.eval.refine_iterations = {1};
  one.eval.refine_contact_rounds = 2;
  one.validate();
  const EvalResult only = evaluate(one, dir.file("model.safetensors"), nullptr);
  ASSERT_EQ(only.cases.size(), 1u);
  EXPECT_EQ(only.cases[0].motion, r.cases.back().motion);
  std::set<std::string> only_rollouts, only_one_step;
  for (const RolloutStats& s : only.cases[0].rollouts) {
    only_rollouts.insert(s.method);
    EXPECT_EQ(s.nonfinite_frames, 0) << s.method;
  }
  for (const OneStepStats& s : only.cases[0].one_step) only_one_step.insert(s.method);
  EXPECT_TRUE(only_rollouts.count("network_newton_1_refresh"));
  EXPECT_FALSE(only_one_step.count("network_newton_1_refresh"));
  // An unknown motion is named with the held-out ones.
  one.eval.motions = {"no_such_motion"};
  try {
    evaluate(one, dir.file("model.safetensors"), nullptr);
    FAIL() << "an unknown motion was accepted";
  } catch (const TrainError& e) {
    EXPECT_NE(std::string(e.what()).find("'no_such_motion' is not a held-out motion"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(r.cases.back().motion), std::string::npos) << e.what();
  }
}

// The split pools a garment's motions, cuts at the median gap of coasting's samples, and gives
// each half's median r; a second garment gets its own threshold.
TEST(Evaluation, EnergySplitPoolsMotionsAndCutsAtTheMedianGap) {
  const auto stats = [](const std::string& method, std::vector<double> r, std::vector<double> gap) {
    OneStepStats s;
    s.method = method;
    s.samples = static_cast<int>(r.size());
    s.sample_r = std::move(r);
    s.sample_gap_j = std::move(gap);
    return s;
  };
  EvalResult result;
  EvalCase a{"cape", "walk", true, {}, {}};
  a.one_step = {stats("coasting", {1, 1}, {0.001, 10.0}),
                stats("network", {3.0, 0.1}, {0.001, 10.0})};
  EvalCase b{"cape", "swing", true, {}, {}};
  // The network's r is missing on one step (no r where its prediction was not finite).
  b.one_step = {stats("coasting", {1, 1}, {0.002, 5.0}), stats("network", {5.0}, {0.002})};
  EvalCase c{"skirt", "walk", false, {}, {}};
  c.one_step = {stats("coasting", {1, 1, 1}, {1.0, 2.0, 3.0}),
                stats("network", {0.5, 0.4, 0.3}, {1.0, 2.0, 3.0})};
  result.cases = {a, b, c};
  const std::vector<EnergySplit> split = energy_split(result);
  ASSERT_EQ(split.size(), 4u);
  EXPECT_EQ(split[0].garment, "cape");
  EXPECT_EQ(split[0].method, "coasting");
  EXPECT_DOUBLE_EQ(split[0].threshold_j, 0.5 * (0.002 + 5.0));  // median of 4 gaps
  EXPECT_EQ(split[1].method, "network");
  EXPECT_EQ(split[1].low_samples, 2);  // gaps 0.001 and 0.002
  EXPECT_DOUBLE_EQ(split[1].low_median_r, 4.0);
  EXPECT_EQ(split[1].high_samples, 1);
  EXPECT_DOUBLE_EQ(split[1].high_median_r, 0.1);
  EXPECT_EQ(split[3].garment, "skirt");
  EXPECT_DOUBLE_EQ(split[3].threshold_j, 2.0);
  EXPECT_EQ(split[3].low_samples, 1);  // below 2 J: the 1 J step only
  EXPECT_DOUBLE_EQ(split[3].low_median_r, 0.5);
  EXPECT_EQ(split[3].high_samples, 2);
  EXPECT_DOUBLE_EQ(split[3].high_median_r, 0.35);
  EXPECT_TRUE(energy_split(EvalResult{}).empty());
}

}  // namespace
}  // namespace hood_cloth
