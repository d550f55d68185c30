// Schedule parsing (reference syntax), network config validation and JSON round trip.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "hood_cloth/model/network_config.h"
#include "hood_cloth/model/schedule.h"

namespace hood_cloth {
namespace {

using Change = ScheduleStep::Change;

TEST(Schedule, HoodDefaultIsTheFifteenStepU) {
  const std::vector<ScheduleStep> s = parse_schedule(kHoodSchedule, 3);
  ASSERT_EQ(s.size(), 15u);
  const std::vector<std::vector<int>> levels = {{0, 1}, {0, 1}, {0, 1}, {1, 2}, {1, 2},
                                                {1, 2}, {2},    {2},    {2},    {1, 2},
                                                {1, 2}, {1, 2}, {0, 1}, {0, 1}, {0, 1}};
  const std::vector<std::vector<int>> body = {{},  {},     {},     {1, 2}, {1, 2}, {1, 2}, {2}, {2},
                                              {2}, {1, 2}, {1, 2}, {1, 2}, {},     {},     {}};
  for (size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s[i].levels, levels[i]) << "step " << i;
    EXPECT_EQ(s[i].body_levels, body[i]) << "step " << i;
  }
  EXPECT_EQ(s[3].change, Change::kDown);
  EXPECT_EQ(s[6].change, Change::kDown);
  EXPECT_EQ(s[9].change, Change::kUp);
  EXPECT_EQ(s[12].change, Change::kUp);
  EXPECT_EQ(s[0].change, Change::kNone);
  EXPECT_EQ(format_schedule(s), kHoodSchedule);
  EXPECT_EQ(schedule_levels(s), (std::vector<int>{0, 1, 2}));
}

TEST(Schedule, WhitespaceAndOrderAreKept) {
  const auto s = parse_schedule(" c0 , f | d: c1 ,c0 | u:f ", 3);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].levels, (std::vector<int>{1, 0}));
  EXPECT_EQ(s[1].body_levels, (std::vector<int>{1, 2}));
  EXPECT_TRUE(s[2].body_levels.empty());
  EXPECT_EQ(format_schedule(s), "c0,f|d:c1,c0|u:f");
  EXPECT_EQ(parse_schedule("f", 1).size(), 1u);
}

TEST(Schedule, ErrorsNameTheStepAndReason) {
  const auto expect = [](const std::string& text, int levels, const std::string& fragment) {
    try {
      parse_schedule(text, levels);
      FAIL() << text;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect("", 3, "empty");
  expect("f||c0", 3, "step 2: no edge levels");
  expect("f,x1", 3, "unknown edge level 'x1'");
  expect("f,c2", 3, "level 'c2' needs 4 hierarchy levels");
  expect("f,f", 3, "listed twice");
  expect("q:f", 3, "unknown prefix");
  expect("f|u:f", 3, "step 2: 'u:' without an open 'd:'");
  expect("d:", 3, "no edge levels");
  expect("c", 3, "unknown edge level");
  expect("c99999", 3, "too large");
}

TEST(NetworkConfig, ValidatesAndRoundTripsThroughJson) {
  NetworkConfig c;
  c.latent_size = 64;
  c.mlp_hidden_layers = 1;
  c.schedule = "f,c0|d:c0,c1|u:f,c0";
  c.material_range.mu_max = 70000;
  c.validate("test");
  EXPECT_EQ(c.node_input_size(), 24);
  const NetworkConfig d = NetworkConfig::from_json(c.to_json(), "json");
  EXPECT_EQ(d.to_json(), c.to_json());
  EXPECT_EQ(d.latent_size, 64);
  EXPECT_EQ(d.material_range.mu_max, 70000);

  NetworkConfig bad = c;
  bad.latent_size = 0;
  EXPECT_THROW(bad.validate("t"), ModelError);
  bad = c;
  bad.num_coarse_levels = 0;  // c0 no longer exists
  EXPECT_THROW(bad.validate("t"), ModelError);
  bad = c;
  bad.material_range.bending_min = bad.material_range.bending_max;
  EXPECT_THROW(bad.validate("t"), ModelError);
  EXPECT_THROW(NetworkConfig::from_json("{\"latent_size\": 3}", "j"), ModelError);
  // A model file is input: sizes that would overflow int or ask for absurd shapes are errors,
  // and so is a float where an integer belongs (get<int>() of 1e20 was undefined behaviour).
  bad = c;
  bad.node_type_embedding_size = std::numeric_limits<int>::max();  // node_input_size overflowed
  EXPECT_THROW(bad.validate("t"), ModelError);
  bad = c;
  bad.mlp_hidden_layers = 1000000000;  // parameter_shapes looped for ever
  EXPECT_THROW(bad.validate("t"), ModelError);
  for (const char* value : {"1e20", "2.5", "4294967296", "-4294967296"}) {
    std::string text = c.to_json();
    const std::string key = "\"latent_size\":64";
    ASSERT_NE(text.find(key), std::string::npos) << text;
    text.replace(text.find(key), key.size(), std::string("\"latent_size\":") + value);
    try {
      NetworkConfig::from_json(text, "j");
      ADD_FAILURE() << "no ModelError for latent_size " << value;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find("'latent_size' is"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(NetworkConfig::from_json("nope", "j"), ModelError);
}

TEST(NetworkConfig, JacobiStepFieldsRoundTripAndAreOptionalInOldFiles) {
  NetworkConfig c;
  c.jacobi_step_feature = true;
  c.feature_thickness = 6e-4;
  c.feature_gravity = 9.7;
  EXPECT_EQ(c.node_input_size(), 27);
  EXPECT_EQ(c.node_normalized_features(), 11);
  const NetworkConfig d = NetworkConfig::from_json(c.to_json(), "json");
  EXPECT_TRUE(d.jacobi_step_feature);
  EXPECT_EQ(d.feature_thickness, 6e-4);
  EXPECT_EQ(d.feature_gravity, 9.7);
  EXPECT_EQ(d.to_json(), c.to_json());

  // A file written before the feature existed: no such keys, the feature off.
  nlohmann::json old = nlohmann::json::parse(c.to_json());
  old.erase("jacobi_step_feature");
  old.erase("feature_thickness");
  old.erase("feature_gravity");
  const NetworkConfig o = NetworkConfig::from_json(old.dump(), "old");
  EXPECT_FALSE(o.jacobi_step_feature);
  EXPECT_EQ(o.node_input_size(), 24);

  nlohmann::json wrong = nlohmann::json::parse(c.to_json());
  wrong["jacobi_step_feature"] = "yes";
  EXPECT_THROW(NetworkConfig::from_json(wrong.dump(), "j"), ModelError);
  NetworkConfig bad = c;
  bad.feature_thickness = 0.0;
  EXPECT_THROW(bad.validate("t"), ModelError);
  bad = c;
  bad.feature_gravity = std::nan("");
  EXPECT_THROW(bad.validate("t"), ModelError);
}

TEST(NetworkConfig, MaterialFeaturesSpanTheUnitIntervalOverTheRange) {
  const MaterialRange r;
  Material lo, hi, mid;
  lo.bending = r.bending_min, lo.mu = r.mu_min, lo.lambda = r.lambda_min;
  hi.bending = r.bending_max, hi.mu = r.mu_max, hi.lambda = r.lambda_max;
  mid.bending = std::sqrt(r.bending_min * r.bending_max);  // geometric middle: log scale
  mid.mu = std::sqrt(r.mu_min * r.mu_max);
  mid.lambda = 0.5 * (r.lambda_min + r.lambda_max);  // linear
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(material_features(lo, r)[i], 0.0f, 1e-6);
    EXPECT_NEAR(material_features(hi, r)[i], 1.0f, 1e-6);
    EXPECT_NEAR(material_features(mid, r)[i], 0.5f, 1e-6);
  }
}

}  // namespace
}  // namespace hood_cloth
