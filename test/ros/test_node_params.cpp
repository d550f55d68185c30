#include <gtest/gtest.h>

#include <string>

#include "hood_cloth/ros/node_params.h"

namespace hood_cloth {
namespace {

XmlRpc::XmlRpcValue minimal() {
  XmlRpc::XmlRpcValue v;
  v["scene"] = "package://hood_cloth/config/scenes/default.yaml";
  return v;
}

std::string error_of(const XmlRpc::XmlRpcValue& v) {
  try {
    NodeParams::from_xmlrpc(v, "/cloth_node");
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(NodeParams, DefaultsFromTheSceneAlone) {
  const NodeParams p = NodeParams::from_xmlrpc(minimal(), "/cloth_node");
  EXPECT_EQ(p.scene, "package://hood_cloth/config/scenes/default.yaml");
  EXPECT_TRUE(p.solver.empty());
  EXPECT_TRUE(p.body_input_auto);
  EXPECT_EQ(p.urdf_param, "robot_description");
  EXPECT_EQ(p.output_ns, "hood_cloth");
  EXPECT_TRUE(p.lazy_subscribe);
  EXPECT_EQ(p.lead_in_steps, 0);
}

TEST(NodeParams, ReadsTheNetworkSolversModelAndThreads) {
  XmlRpc::XmlRpcValue v = minimal();
  v["solver"] = "network";
  v["weights"] = "package://hood_cloth/models/default/model.safetensors";
  v["threads"] = 2;
  const NodeParams p = NodeParams::from_xmlrpc(v, "/cloth_node");
  EXPECT_EQ(p.solver, "network");
  EXPECT_EQ(p.weights, "package://hood_cloth/models/default/model.safetensors");
  EXPECT_EQ(p.threads, 2);
  EXPECT_EQ(NodeParams::from_xmlrpc(minimal(), "/cloth_node").threads, -1);  // the scene's
  v["threads"] = -2;
  EXPECT_NE(error_of(v).find("/cloth_node/threads"), std::string::npos) << error_of(v);
  v["threads"] = 1;
  v["weights"] = 3;
  EXPECT_NE(error_of(v).find("/cloth_node/weights: expected a string"), std::string::npos)
      << error_of(v);
}

TEST(NodeParams, ReadsEverySection) {
  XmlRpc::XmlRpcValue v = minimal();
  v["solver"] = "newton";
  v["body"]["input"] = "body_mesh";
  v["body"]["mesh_topic"] = "skin";
  v["body"]["world_frame"] = "map";
  v["body"]["tf_timeout"] = 1;  // an integer where a number is expected is fine
  v["body"]["queue_size"] = 3;
  v["time"]["max_gap"] = 2.5;
  v["time"]["lead_in_steps"] = 12;
  v["output"]["namespace"] = "cloth";
  v["output"]["points"] = false;
  v["output"]["strain_color_max"] = 0.05;
  v["tuning"]["lame_mu"] = 1000.0;  // dynamic_reconfigure's: checked, not read
  v["diagnostic_period"] = 2.0;     // diagnostic_updater's: skipped
  const NodeParams p = NodeParams::from_xmlrpc(v, "/cloth_node");
  EXPECT_EQ(p.solver, "newton");
  EXPECT_FALSE(p.body_input_auto);
  EXPECT_EQ(p.body_input, BodyInput::kBodyMesh);
  EXPECT_STREQ(to_string(p.body_input), "body_mesh");
  EXPECT_EQ(p.body_mesh_topic, "skin");
  EXPECT_EQ(p.world_frame, "map");
  EXPECT_DOUBLE_EQ(p.tf_timeout, 1.0);
  EXPECT_EQ(p.queue_size, 3);
  EXPECT_DOUBLE_EQ(p.max_gap, 2.5);
  EXPECT_EQ(p.lead_in_steps, 12);
  EXPECT_EQ(p.output_ns, "cloth");
  EXPECT_FALSE(p.publish_points);
  EXPECT_TRUE(p.publish_mesh);
  EXPECT_DOUBLE_EQ(p.strain_color_max, 0.05);
}

TEST(NodeParams, ErrorsNameTheParameter) {
  EXPECT_NE(error_of(XmlRpc::XmlRpcValue()).find("/cloth_node/scene: required"), std::string::npos);

  XmlRpc::XmlRpcValue typo = minimal();
  typo["body"]["inptu"] = "tf";
  EXPECT_NE(error_of(typo).find("/cloth_node/body/inptu: unknown parameter"), std::string::npos)
      << error_of(typo);

  XmlRpc::XmlRpcValue type = minimal();
  type["time"]["max_gap"] = "long";
  EXPECT_NE(error_of(type).find("/cloth_node/time/max_gap: expected a number, got a string"),
            std::string::npos)
      << error_of(type);

  XmlRpc::XmlRpcValue range = minimal();
  range["body"]["queue_size"] = 0;
  EXPECT_NE(error_of(range).find("/cloth_node/body/queue_size: 0 is not in [1, 10000]"),
            std::string::npos)
      << error_of(range);

  XmlRpc::XmlRpcValue solver = minimal();
  solver["solver"] = "magic";
  EXPECT_NE(error_of(solver).find("'magic' is not one of newton, network"), std::string::npos);

  XmlRpc::XmlRpcValue input = minimal();
  input["body"]["input"] = "mocap";
  EXPECT_NE(error_of(input).find("/cloth_node/body/input: 'mocap'"), std::string::npos);

  XmlRpc::XmlRpcValue section = minimal();
  section["output"] = 3;
  EXPECT_NE(error_of(section).find("/cloth_node/output: expected a mapping"), std::string::npos);
}

// dynamic_reconfigure would ignore a misspelt knob and clamp an out-of-range one silently.
TEST(NodeParams, TuningStartValuesAreCheckedAgainstTheKnobs) {
  XmlRpc::XmlRpcValue good = minimal();
  good["tuning"]["strain_limit"] = 0.2;
  good["tuning"]["lift_out_of_body"] = true;
  good["tuning"]["max_iterations"] = 20;
  good["tuning"]["gravity"] = 10;  // an integer for a number
  good["tuning"]["material_garment"] = "skirt";
  EXPECT_EQ(error_of(good), "");

  XmlRpc::XmlRpcValue typo = minimal();
  typo["tuning"]["strain_limt"] = 0.2;
  EXPECT_NE(error_of(typo).find("/cloth_node/tuning/strain_limt: unknown parameter (known here: "),
            std::string::npos)
      << error_of(typo);
  EXPECT_NE(error_of(typo).find("strain_limit"), std::string::npos) << error_of(typo);

  XmlRpc::XmlRpcValue range = minimal();
  range["tuning"]["strain_limit"] = 12.0;
  EXPECT_NE(error_of(range).find("/cloth_node/tuning/strain_limit: 12 is not in [0, 10]"),
            std::string::npos)
      << error_of(range);
  range["tuning"]["strain_limit"] = 0.2;
  range["tuning"]["max_iterations"] = 0;
  EXPECT_NE(error_of(range).find("/cloth_node/tuning/max_iterations: 0 is not in [1, 500]"),
            std::string::npos)
      << error_of(range);

  XmlRpc::XmlRpcValue type = minimal();
  type["tuning"]["lift_out_of_body"] = "yes";
  EXPECT_NE(
      error_of(type).find("/cloth_node/tuning/lift_out_of_body: expected a boolean, got a string"),
      std::string::npos)
      << error_of(type);

  XmlRpc::XmlRpcValue section = minimal();
  section["tuning"] = 1.0;
  EXPECT_NE(error_of(section).find("/cloth_node/tuning: expected a mapping"), std::string::npos)
      << error_of(section);
}

}  // namespace
}  // namespace hood_cloth
