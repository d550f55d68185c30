// Client of cloth_node_network.test: cloth_node with `solver: network` on a small random model
// (test/common/random_model.h; no trained model needed). The model file is written here, so the
// node runs in this process (the same ClothNode class the cloth_node executable runs): the flag
// scene (test/rostest/data/flag_scene.yaml) driven by joint states on its own topic, answered
// with one mesh per input frame at the input's stamp; the diagnostics name the solver; the step
// corrections are turned on at run time through ~tuning; bad weights fail at start-up naming the
// parameter and the file.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <dynamic_reconfigure/Reconfigure.h>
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

// Publishes the arm's joint state `angle` (rad) at stamp t (s) on `pub` and waits until
// `has_mesh(stamp in ns)` holds: the node's answer to that body frame.
::testing::AssertionResult answered(const ros::Publisher& pub, double t, double angle,
                                    const std::function<bool(uint64_t)>& has_mesh) {
  sensor_msgs::JointState js;
  js.header.stamp = ros::Time(t);
  js.name = {"arm_joint"};
  js.position = {angle};
  pub.publish(js);
  const uint64_t key = ros::Time(t).toNSec();
  if (wait_for([&] { return has_mesh(key); }, 20.0)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no mesh for the body frame at " << t << " s";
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
  const auto has_mesh = [&](uint64_t stamp) {
    std::lock_guard<std::mutex> lock(mutex);
    return meshes.count(stamp) > 0;
  };
  for (int k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(answered(js_pub, t0 + k * kDt, 0.3 * std::sin(2.0 * k * kDt), has_mesh));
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

// ~tuning's strain_limit and lift_out_of_body turn on the network's step corrections while the
// node runs: the configuration applied holds them, the diagnostics name them in the solver and
// count the edges the limit shortened, and the random network's steps, which stretch the flag
// past the guard's bound (Newton replaces them above), are published without Newton once the
// limit holds them at 20%.
TEST_F(NetworkNode, TuningTurnsOnTheStepCorrections) {
  auto p = params();
  p["body/joint_states_topic"] = XmlRpc::XmlRpcValue("/tune/joint_states");
  p["output/namespace"] = XmlRpc::XmlRpcValue("tune_cloth");
  p["diagnostic_period"] = XmlRpc::XmlRpcValue(0.1);
  set_params("/cloth_tune", p);
  ros::NodeHandle nh;
  std::mutex mutex;
  std::map<uint64_t, GarmentMesh::ConstPtr> meshes;
  std::map<std::string, std::string> diagnostics;  // the latest value of each key
  ros::Subscriber mesh_sub =
      nh.subscribe<GarmentMesh>("/tune_cloth/flag/mesh", 100, [&](const GarmentMesh::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        meshes[m->header.stamp.toNSec()] = m;
      });
  ros::Subscriber diag_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& st : m->status) {
          if (st.name.rfind("cloth_tune: ", 0) != 0) continue;
          for (const auto& kv : st.values) diagnostics[kv.key] = kv.value;
        }
      });
  ros::Publisher js_pub = nh.advertise<sensor_msgs::JointState>("/tune/joint_states", 100);
  ClothNode node(nh, ros::NodeHandle("/cloth_tune"), "/cloth_tune");
  ASSERT_TRUE(wait_for([&] { return js_pub.getNumSubscribers() > 0; }, 30.0));
  double t = 2000.0;
  // Publishes `frames` joint states and waits for each one's mesh.
  const auto has_mesh = [&](uint64_t stamp) {
    std::lock_guard<std::mutex> lock(mutex);
    return meshes.count(stamp) > 0;
  };
  const auto play = [&](int frames) {
    for (int k = 0; k < frames; ++k, t += kDt) {
      ASSERT_TRUE(answered(js_pub, t, 0.3 * std::sin(2.0 * (t - 2000.0)), has_mesh));
    }
  };
  // The latest diagnostics value of `key` once `ready` holds for them; "" when it never does.
  const auto diagnostic =
      [&](const std::string& key,
          const std::function<bool(const std::map<std::string, std::string>&)>& ready) {
        std::string value;
        wait_for(
            [&] {
              std::lock_guard<std::mutex> lock(mutex);
              if (!ready(diagnostics)) return false;
              const auto it = diagnostics.find(key);
              value = it == diagnostics.end() ? "" : it->second;
              return true;
            },
            10.0);
        return value;
      };
  const std::string replaced = "flag: network steps replaced by Newton";
  const std::string shortened = "flag: edges shortened by the strain limit (last step)";
  play(10);
  const std::string before =
      diagnostic(replaced, [&](const auto& d) { return d.count(replaced) > 0; });
  ASSERT_FALSE(before.empty());
  EXPECT_GT(std::stol(before), 0);  // the plain random network's steps
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(diagnostics.count(shortened), 0u);
  }

  ros::ServiceClient tuning =
      nh.serviceClient<dynamic_reconfigure::Reconfigure>("/cloth_tune/tuning/set_parameters");
  ASSERT_TRUE(tuning.waitForExistence(ros::Duration(10.0)));
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::DoubleParameter limit;
  limit.name = "strain_limit";
  limit.value = 0.2;
  srv.request.config.doubles.push_back(limit);
  dynamic_reconfigure::BoolParameter lift;
  lift.name = "lift_out_of_body";
  lift.value = true;
  srv.request.config.bools.push_back(lift);
  dynamic_reconfigure::IntParameter smoothing;
  smoothing.name = "smoothing_iterations";
  smoothing.value = 3;
  srv.request.config.ints.push_back(smoothing);
  ASSERT_TRUE(tuning.call(srv));
  bool limit_applied = false, lift_applied = false;
  for (const auto& d : srv.response.config.doubles)
    limit_applied = limit_applied || (d.name == "strain_limit" && d.value == 0.2);
  for (const auto& b : srv.response.config.bools)
    lift_applied = lift_applied || (b.name == "lift_out_of_body" && b.value);
  EXPECT_TRUE(limit_applied);
  EXPECT_TRUE(lift_applied);

  const auto corrected = [&](const std::map<std::string, std::string>& d) {
    const auto solver = d.find("solver");
    return solver != d.end() &&
           solver->second.find("edges stretched past 20% shortened to it") != std::string::npos &&
           d.count(shortened) > 0;
  };
  play(1);
  const std::string at_switch = diagnostic(replaced, corrected);
  ASSERT_FALSE(at_switch.empty()) << "the diagnostics never showed the corrections";
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_NE(diagnostics.at("solver").find(", 3 Jacobi-PCG smoothing iteration(s)"),
              std::string::npos)
        << diagnostics.at("solver");
    EXPECT_NE(diagnostics.at("solver").find(", free vertices inside the body lifted out"),
              std::string::npos)
        << diagnostics.at("solver");
  }
  play(15);
  long most_shortened = 0;
  const std::string after = diagnostic(replaced, [&](const auto& d) {
    if (!corrected(d)) return false;
    most_shortened = std::max(most_shortened, std::stol(d.at(shortened)));
    return most_shortened > 0;
  });
  EXPECT_GT(most_shortened, 0) << "the limit never shortened an edge of the random network's steps";
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(std::stol(after), std::stol(at_switch)) << "Newton still replaced corrected steps";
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
