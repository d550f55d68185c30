// Every configuration file the package ships loads and validates the way its user starts it: the
// node's parameter files as cloth_node reads them, each scene with its model and motion.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hood_cloth/ros/node_params.h"
#include "hood_cloth/ros/scene_motion.h"
#include "hood_cloth/sim/simulator.h"

namespace hood_cloth {
namespace {

namespace fs = std::filesystem;

// YAML as `rosparam load` gives it to the node: booleans, integers, numbers, strings, mappings
// and lists keep their types (a quoted scalar stays a string).
XmlRpc::XmlRpcValue to_xmlrpc(const YAML::Node& node) {
  XmlRpc::XmlRpcValue v;
  if (node.IsMap()) {
    for (const auto& kv : node) v[kv.first.as<std::string>()] = to_xmlrpc(kv.second);
    if (node.size() == 0) v.begin();  // an empty mapping is still a mapping
  } else if (node.IsSequence()) {
    v.setSize(static_cast<int>(node.size()));
    for (size_t i = 0; i < node.size(); ++i) v[static_cast<int>(i)] = to_xmlrpc(node[i]);
  } else if (node.IsScalar()) {
    const std::string text = node.Scalar();
    if (node.Tag() == "!") return XmlRpc::XmlRpcValue(text);  // quoted
    if (text == "true" || text == "false") return XmlRpc::XmlRpcValue(text == "true");
    int i = 0;
    double d = 0.0;
    if (YAML::convert<int>::decode(node, i)) return XmlRpc::XmlRpcValue(i);
    if (YAML::convert<double>::decode(node, d)) return XmlRpc::XmlRpcValue(d);
    return XmlRpc::XmlRpcValue(text);
  }
  return v;
}

std::vector<std::string> shipped(const std::string& folder) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(HOOD_SOURCE_DIR) / "config" / folder)) {
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

const std::map<std::string, std::string> kPackages{{"hood_cloth", HOOD_SOURCE_DIR}};

TEST(ShippedConfigs, TheYamlReaderKeepsRosparamTypes) {
  XmlRpc::XmlRpcValue v =
      to_xmlrpc(YAML::Load("{a: 1, b: 0.5, c: true, d: '3', e: text, f: {g: -1}, h: [1, x]}"));
  EXPECT_EQ(v["a"].getType(), XmlRpc::XmlRpcValue::TypeInt);
  EXPECT_EQ(v["b"].getType(), XmlRpc::XmlRpcValue::TypeDouble);
  EXPECT_EQ(v["c"].getType(), XmlRpc::XmlRpcValue::TypeBoolean);
  EXPECT_EQ(v["d"].getType(), XmlRpc::XmlRpcValue::TypeString);
  EXPECT_EQ(v["e"].getType(), XmlRpc::XmlRpcValue::TypeString);
  EXPECT_EQ(v["f"].getType(), XmlRpc::XmlRpcValue::TypeStruct);
  EXPECT_EQ(v["h"].size(), 2);
}

// config/node/*.yaml: the parameters (tuning included), the scene they name with the solver and
// model they ask for, the body input that scene takes, and its motion.
TEST(ShippedConfigs, EveryNodeParameterFileStartsItsScene) {
  const std::vector<std::string> files = shipped("node");
  ASSERT_GE(files.size(), 3u);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const NodeParams params = NodeParams::from_xmlrpc(to_xmlrpc(YAML::LoadFile(file)), file);
    const SceneConfig config = load_node_scene(params, HOOD_SOURCE_DIR, kPackages, file);
    const BodyInput input = node_body_input(params, config, file);
    const SceneModel model = SceneModel::build(config);
    EXPECT_FALSE(model.garments.empty());
    EXPECT_EQ(model.network != nullptr, config.solver == "network");
    EXPECT_EQ(model.body.has_value(), input == BodyInput::kJointStates);
    const SceneMotion motion(model);
    EXPECT_GT(motion.motion().times.size(), 1u);
  }
}

// config/scenes/*.yaml: hood_sim's and the node's scenes, each with its garments and motion.
TEST(ShippedConfigs, EverySceneBuildsWithItsMotion) {
  const std::vector<std::string> files = shipped("scenes");
  ASSERT_GE(files.size(), 5u);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const SceneModel model = SceneModel::build(SceneConfig::load(file));
    EXPECT_FALSE(model.garments.empty());
    const SceneMotion motion(model);
    EXPECT_GT(motion.motion().times.size(), 1u);
  }
}

TEST(ShippedConfigs, NodeSceneErrorsNameTheParameter) {
  const auto error = [](const NodeParams& params) {
    try {
      const SceneConfig config = load_node_scene(params, HOOD_SOURCE_DIR, kPackages, "/cloth");
      node_body_input(params, config, "/cloth");
    } catch (const ParamError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  NodeParams params;
  params.scene = "package://hood_cloth/config/scenes/nowhere.yaml";
  EXPECT_NE(error(params).find("/cloth/scene: "), std::string::npos) << error(params);

  params.scene = "package://hood_cloth/config/scenes/default.yaml";
  EXPECT_EQ(error(params), "");
  params.max_gap = 0.01;
  EXPECT_NE(error(params).find("/cloth/time/max_gap: 0.01 s must exceed the dt of the scene "),
            std::string::npos)
      << error(params);

  params.max_gap = 0.5;
  params.body_input_auto = false;
  params.body_input = BodyInput::kTf;
  EXPECT_NE(error(params).find("/cloth/body/input: 'tf' does not fit the scene "),
            std::string::npos)
      << error(params);

  params.body_input_auto = true;
  params.solver = "network";
  params.weights = "models/none.safetensors";
  EXPECT_NE(error(params).find("/cloth/weights"), std::string::npos) << error(params);
}

}  // namespace
}  // namespace hood_cloth
