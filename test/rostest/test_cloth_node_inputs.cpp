// Client of cloth_node_inputs.test: the towel scene driven by tf alone (node cloth_tf) and by a
// body-mesh topic (node cloth_mesh). Checks that every body frame is answered at its stamp, that
// the pinned corners follow the grippers, and that bad body meshes are skipped.
#include <gtest/gtest.h>
#include <hood_cloth/BodyMesh.h>
#include <hood_cloth/GarmentMesh.h>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {
namespace {

constexpr double kDt = 1.0 / 30.0;

std::string data_dir() { return std::string(HOOD_SOURCE_DIR) + "/test/rostest/data"; }

Isometry translation(double x, double y, double z) {
  Isometry t = Isometry::Identity();
  t.translation() = Vec3(x, y, z);
  return t;
}

const Isometry kLeftRest = translation(0.6, 0.2, 1.4);
const Isometry kRightRest = translation(0.6, -0.2, 1.4);

// The towel's meshes from one node's output namespace, by stamp.
class Towel {
 public:
  Towel(ros::NodeHandle& nh, const std::string& ns)
      : sub_(nh.subscribe<GarmentMesh>(ns + "/towel/mesh", 100,
                                       [this](const GarmentMesh::ConstPtr& m) {
                                         std::lock_guard<std::mutex> lock(mutex_);
                                         by_stamp_[m->header.stamp.toNSec()] = m;
                                       })) {}
  GarmentMesh::ConstPtr at(double t, double seconds) {
    const auto key = ros::Time(t).toNSec();
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (ros::ok()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (const auto it = by_stamp_.find(key); it != by_stamp_.end()) return it->second;
      }
      if (std::chrono::steady_clock::now() > end) return nullptr;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return nullptr;
  }

 private:
  std::mutex mutex_;
  std::map<uint64_t, GarmentMesh::ConstPtr> by_stamp_;
  ros::Subscriber sub_;
};

struct Inputs {
  ros::NodeHandle nh;
  ros::Publisher tf = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
  ros::Publisher body = nh.advertise<BodyMesh>("/body_mesh", 10);
  Towel from_tf{nh, "/tf_cloth"}, from_mesh{nh, "/mesh_cloth"};

  void transforms(double t, const std::map<std::string, Isometry>& frames) {
    tf2_msgs::TFMessage msg;
    for (const auto& [name, pose] : frames) {
      geometry_msgs::TransformStamped ts = tf2::eigenToTransform(pose);
      ts.header.frame_id = "world";
      ts.header.stamp = ros::Time(t);
      ts.child_frame_id = name;
      msg.transforms.push_back(ts);
    }
    tf.publish(msg);
  }
  bool connected() {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end) {
      // Both nodes on /tf (one connection per process) and cloth_mesh on the body meshes.
      if (tf.getNumSubscribers() >= 2 && body.getNumSubscribers() >= 1) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
};

Inputs* inputs = nullptr;

int pin(const std::string& set) {
  static const SceneConfig scene = SceneConfig::load(data_dir() + "/towel_scene.yaml");
  for (const auto& p : scene.garments.front().pins) {
    if (p.name == set) return p.vertices.front();
  }
  return -1;
}

Vec3 vertex(const GarmentMesh& m, int v) {
  const auto& p = m.vertices.at(static_cast<size_t>(v));
  return Vec3(p.x, p.y, p.z);
}

// A 0.3 m box below the towel (8 vertices, 12 triangles, outward).
BodyMesh box(double t, bool with_triangles, const std::string& frame = "world") {
  BodyMesh m;
  m.header.stamp = ros::Time(t);
  m.header.frame_id = frame;
  for (int i = 0; i < 8; ++i) {
    geometry_msgs::Point p;
    p.x = 0.6 + ((i & 1) ? 0.15 : -0.15);
    p.y = (i & 2) ? 0.15 : -0.15;
    p.z = 0.6 + ((i & 4) ? 0.15 : -0.15);
    m.vertices.push_back(p);
  }
  if (with_triangles) {
    m.triangles = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                   2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  }
  return m;
}

TEST(ClothNodeInputs, Connects) { ASSERT_TRUE(inputs->connected()); }

TEST(ClothNodeInputs, TfAloneDrivesTheTowel) {
  const TriMesh rest = load_mesh(data_dir() + "/towel.obj");
  const int left = pin("left_corner"), right = pin("right_corner");
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  for (int k = 0; k < 20; ++k) {
    const double t = 50.0 + k * kDt;
    const Isometry l = translation(0.005 * k, 0, 0.01 * k) * kLeftRest;
    const Isometry r = translation(-0.005 * k, 0, 0) * kRightRest;
    inputs->transforms(t, {{"gripper_left", l}, {"gripper_right", r}});
    const auto towel = inputs->from_tf.at(t, 10);
    ASSERT_TRUE(towel) << "no answer to the gripper transform at " << t;
    EXPECT_EQ(towel->header.frame_id, "world");
    EXPECT_LT(
        (vertex(*towel, left) - l * kLeftRest.inverse() * Vec3(rest.vertices.row(left).transpose()))
            .norm(),
        1e-6);
    EXPECT_LT((vertex(*towel, right) -
               r * kRightRest.inverse() * Vec3(rest.vertices.row(right).transpose()))
                  .norm(),
              1e-6);
  }
}

TEST(ClothNodeInputs, BodyMeshTopicDrivesTheTowelAndBadMeshesAreSkipped) {
  double t = 80.0;
  const auto frame = [&](const BodyMesh& mesh) {
    inputs->transforms(t, {{"gripper_left", kLeftRest},
                           {"gripper_right", kRightRest},
                           {"body", translation(0, 0, 0.05)}});
    inputs->body.publish(mesh);
  };
  for (int k = 0; k < 10; ++k, t += kDt) {
    frame(box(t, k == 0));  // triangles in the first message only: "same as before"
    const auto towel = inputs->from_mesh.at(t, 10);
    ASSERT_TRUE(towel) << "no answer to the body mesh at " << t;
    EXPECT_EQ(towel->header.stamp, ros::Time(t));
  }
  // Out-of-range triangle indices, a wrong vertex count, a NaN vertex: skipped, not answered.
  BodyMesh bad_index = box(t, true);
  bad_index.triangles[5] = 99;
  frame(bad_index);
  EXPECT_FALSE(inputs->from_mesh.at(t, 1.5)) << "out-of-range indices answered";
  t += kDt;
  BodyMesh short_mesh = box(t, false);
  short_mesh.vertices.pop_back();
  frame(short_mesh);
  EXPECT_FALSE(inputs->from_mesh.at(t, 1.5)) << "wrong vertex count answered";
  t += kDt;
  BodyMesh nan_mesh = box(t, false);
  nan_mesh.vertices[3].z = std::nan("");
  frame(nan_mesh);
  EXPECT_FALSE(inputs->from_mesh.at(t, 1.5)) << "NaN vertex answered";
  t += kDt;
  // It keeps serving, also for a body given in another tf frame.
  frame(box(t, false, "body"));
  EXPECT_TRUE(inputs->from_mesh.at(t, 10)) << "body mesh in the frame 'body'";
  t += kDt;
  frame(box(t, false));
  const auto last = inputs->from_mesh.at(t, 10);
  ASSERT_TRUE(last);
  for (const auto& p : last->vertices) ASSERT_TRUE(std::isfinite(p.x + p.y + p.z));
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_cloth_node_inputs");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  hood_cloth::Inputs inputs;
  hood_cloth::inputs = &inputs;
  const int result = RUN_ALL_TESTS();
  hood_cloth::inputs = nullptr;
  return result;
}
