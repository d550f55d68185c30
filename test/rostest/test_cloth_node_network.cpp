// Client of cloth_node_network.test: cloth_node with `solver: network` on a small random model
// (test/common/random_model.h; no trained model needed). The model file is written here, so the
// node runs in this process (the same ClothNode class the cloth_node executable runs): the flag
// scene (test/rostest/data/flag_scene.yaml) driven by joint states on its own topic, answered
// with one mesh per input frame at the input's stamp; the diagnostics name the solver; bad
// weights fail at start-up naming the parameter and the file.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <hood_cloth/GarmentMesh.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "../common/random_model.h"
#include "../common/temp_dir.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/ros/cloth_node.h"

namespace hood_cloth {
namespace {

constexpr double kDt = 1.0 / 30.0;
const char* const kScene = "package://hood_cloth/test/rostest/data/flag_scene.yaml";

bool wait_for(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end && ros::ok()) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

// Sets the parameters of a node in private namespace `ns` (cleared first).
void set_params(const std::string& ns, const std::map<std::string, XmlRpc::XmlRpcValue>& params) {
  ros::NodeHandle pnh(ns);
  pnh.deleteParam("");
  for (const auto& [key, value] : params) pnh.setParam(key, value);
}

std::string start_up_error(const std::string& ns,
                           const std::map<std::string, XmlRpc::XmlRpcValue>& params) {
  set_params(ns, params);
  try {
    ClothNode node(ros::NodeHandle(), ros::NodeHandle(ns), ns);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class NetworkNode : public ::testing::Test {
 protected:
  testing::TempDir dir;
  std::string weights = dir.file("model.safetensors");
  void SetUp() override {
    save_model(testing::random_model(testing::small_network_config()), weights);
  }
  std::map<std::string, XmlRpc::XmlRpcValue> params() const {
    return {{"scene", XmlRpc::XmlRpcValue(kScene)},
            {"solver", XmlRpc::XmlRpcValue("network")},
            {"weights", XmlRpc::XmlRpcValue(weights)},
            {"body/urdf_param", XmlRpc::XmlRpcValue("")},       // the scene's URDF file
            {"body/root_frame", XmlRpc::XmlRpcValue("world")},  // no tf needed
            {"body/joint_states_topic", XmlRpc::XmlRpcValue("/net/joint_states")},
            {"time/max_gap", XmlRpc::XmlRpcValue(2.0)},
            {"output/namespace", XmlRpc::XmlRpcValue("net_cloth")}};
  }
};

TEST_F(NetworkNode, PublishesAMeshPerInputFrame) {
  set_params("/cloth_net", params());
  ros::NodeHandle nh;
  std::mutex mutex;
  std::map<uint64_t, GarmentMesh::ConstPtr> meshes;
  long non_finite = 0;
  std::string solver;
  long fallbacks = -1;
  ros::Subscriber mesh_sub =
      nh.subscribe<GarmentMesh>("/net_cloth/flag/mesh", 100, [&](const GarmentMesh::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        meshes[m->header.stamp.toNSec()] = m;
        for (const auto& p : m->vertices) non_finite += std::isfinite(p.x + p.y + p.z) ? 0 : 1;
      });
  ros::Subscriber diag_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& s : m->status) {
          if (s.name.rfind("cloth_net: ", 0) != 0) continue;
          for (const auto& kv : s.values) {
            if (kv.key == "solver") solver = kv.value;
            if (kv.key == "flag: network steps replaced by Newton") {
              fallbacks = std::stol(kv.value);
            }
          }
        }
      });
  ros::Publisher js_pub = nh.advertise<sensor_msgs::JointState>("/net/joint_states", 100);

  // The name as the executable gives it (ros::this_node::getName()): the diagnostics drop its
  // first character.
  ClothNode node(nh, ros::NodeHandle("/cloth_net"), "/cloth_net");
  // The node reads its input once its outputs have readers.
  ASSERT_TRUE(wait_for([&] { return js_pub.getNumSubscribers() > 0; }, 30.0));

  const TriMesh rest = load_mesh(std::string(HOOD_SOURCE_DIR) + "/test/rostest/data/flag.obj");
  constexpr int kFrames = 20;
  const double t0 = 1000.0;
  for (int k = 0; k < kFrames; ++k) {
    const double t = t0 + k * kDt;
    sensor_msgs::JointState js;
    js.header.stamp = ros::Time(t);
    js.name = {"arm_joint"};
    js.position = {0.3 * std::sin(2.0 * k * kDt)};
    js_pub.publish(js);
    const uint64_t key = ros::Time(t).toNSec();
    ASSERT_TRUE(wait_for(
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          return meshes.count(key) > 0;
        },
        20.0))
        << "no mesh for the body frame at " << t << " s";
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(meshes.size(), static_cast<size_t>(kFrames));
    EXPECT_EQ(non_finite, 0);
    for (const auto& [stamp, m] : meshes) {
      EXPECT_EQ(m->vertices.size(), static_cast<size_t>(rest.num_vertices()));
      EXPECT_EQ(m->triangles.size(), static_cast<size_t>(3 * rest.num_faces()));
    }
    // The network moved the flag away from its rest shape.
    const auto& last = *meshes.rbegin()->second;
    double moved = 0;
    for (size_t i = 0; i < last.vertices.size(); ++i) {
      const auto& p = last.vertices[i];
      const Vec3 x0 = rest.vertices.row(static_cast<Eigen::Index>(i)).transpose();
      moved = std::max(moved, (Vec3(p.x, p.y, p.z) - x0).norm());
    }
    EXPECT_GT(moved, 1e-6);
  }
  // The diagnostics name the solver and its model.
  EXPECT_TRUE(wait_for(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return !solver.empty();
      },
      10.0));
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(solver.rfind("network (", 0), 0u) << solver;
  EXPECT_NE(solver.find("model.safetensors"), std::string::npos) << solver;
  // The random network's steps stretch the flag beyond the guard's bound: the node published
  // Newton's steps instead, and says so.
  EXPECT_GT(fallbacks, 0);
}

TEST_F(NetworkNode, BadWeightsFailAtStartUp) {
  auto p = params();
  p.erase("weights");
  std::string e = start_up_error("/net_check", p);  // the flag scene's solver is Newton
  EXPECT_NE(e.find("/net_check/weights"), std::string::npos) << e;
  EXPECT_NE(e.find("needs a model"), std::string::npos) << e;

  p["weights"] = XmlRpc::XmlRpcValue(dir.file("no_such_model.safetensors"));
  e = start_up_error("/net_check", p);
  EXPECT_NE(e.find("/net_check/weights"), std::string::npos) << e;
  EXPECT_NE(e.find("no_such_model.safetensors"), std::string::npos) << e;

  std::filesystem::resize_file(weights, std::filesystem::file_size(weights) / 2);
  e = start_up_error("/net_check", params());
  EXPECT_NE(e.find("solver.weights"), std::string::npos) << e;
  EXPECT_NE(e.find("model.safetensors"), std::string::npos) << e;
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_cloth_node_network");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
