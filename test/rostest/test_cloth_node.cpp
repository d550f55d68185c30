// Client of the cloth_node rostests (cloth_node.test: the node; cloth_nodelet.test: the same
// class as a nodelet). The scene (test/rostest/data/scene.yaml): a two-link arm whose arm link
// holds a flag, and a towel held at its top corners by the tf frames gripper_left/right. The
// client writes a body-motion bag, plays it frame by frame, drives the grippers on tf, calls the
// services and feeds bad inputs, checking what the node publishes. Tests run in order and share
// the one node; each starts with a reset.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>
#include <hood_cloth/AttachPins.h>
#include <hood_cloth/DetachPins.h>
#include <hood_cloth/GarmentMesh.h>
#include <hood_cloth/Reset.h>
#include <hood_cloth/SetMaterial.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/Marker.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "../common/temp_dir.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/physics/material.h"
#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/ros/cloth_node.h"
#include "hood_cloth/ros/node_params.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {
namespace {

constexpr double kDt = 1.0 / 30.0;
const char* const kGarments[] = {"flag", "towel"};

std::string data_dir() { return std::string(HOOD_SOURCE_DIR) + "/test/rostest/data"; }

// The vertices of a pin set of the test scene (the node reads the same file).
std::vector<int> pinned(const std::string& garment, const std::string& set) {
  static const SceneConfig scene = SceneConfig::load(data_dir() + "/scene.yaml");
  for (const auto& g : scene.garments) {
    for (const auto& p : g.pins) {
      if (g.name == garment && p.name == set) return p.vertices;
    }
  }
  ADD_FAILURE() << "no pin set " << garment << "/" << set << " in the test scene";
  return {};
}

Isometry translation(double x, double y, double z) {
  Isometry t = Isometry::Identity();
  t.translation() = Vec3(x, y, z);
  return t;
}

Points to_points(const GarmentMesh& m) {
  Points x(static_cast<Eigen::Index>(m.vertices.size()), 3);
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    x.row(static_cast<Eigen::Index>(i)) << m.vertices[i].x, m.vertices[i].y, m.vertices[i].z;
  }
  return x;
}

Vec3 vertex(const GarmentMesh& m, int v) {
  const auto& p = m.vertices[static_cast<size_t>(v)];
  return Vec3(p.x, p.y, p.z);
}

bool finite(const GarmentMesh& m) {
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& p = m.vertices[i];
    const auto& n = m.normals[i];
    const auto& v = m.velocities[i];
    if (!std::isfinite(p.x + p.y + p.z + n.x + n.y + n.z + v.x + v.y + v.z)) return false;
  }
  return true;
}

// What the node publishes, by garment and stamp.
struct Received {
  std::mutex mutex;
  std::map<std::string, std::map<uint64_t, GarmentMesh::ConstPtr>> meshes;
  std::map<std::string, std::map<uint64_t, visualization_msgs::Marker::ConstPtr>> markers;
  std::map<std::string, sensor_msgs::PointCloud2::ConstPtr> clouds;
  diagnostic_msgs::DiagnosticArray::ConstPtr diagnostics;
  long non_finite = 0;
  std::map<std::string, long> mesh_messages;  // by garment, every one received
};

// The client's side of the node: inputs, outputs, services.
class Harness {
 public:
  Harness() {
    js_pub_ = nh_.advertise<sensor_msgs::JointState>("/joint_states", 100);
    tf_pub_ = nh_.advertise<tf2_msgs::TFMessage>("/tf", 100);
    subscribe_outputs();
    diag_sub_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>(
        "/diagnostics", 10, [this](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(received_.mutex);
          for (const auto& s : m->status) {
            if (s.name.find("cloth simulation") != std::string::npos) received_.diagnostics = m;
          }
        });
    reset_ = nh_.serviceClient<Reset>("/cloth_node/reset");
    attach_ = nh_.serviceClient<AttachPins>("/cloth_node/attach_pins");
    detach_ = nh_.serviceClient<DetachPins>("/cloth_node/detach_pins");
    material_ = nh_.serviceClient<SetMaterial>("/cloth_node/set_material");
    tuning_ =
        nh_.serviceClient<dynamic_reconfigure::Reconfigure>("/cloth_node/tuning/set_parameters");
  }

  void subscribe_outputs() {
    for (const std::string g : kGarments) {
      subs_.push_back(nh_.subscribe<GarmentMesh>(
          "/hood_cloth/" + g + "/mesh", 100, [this, g](const GarmentMesh::ConstPtr& m) {
            std::lock_guard<std::mutex> lock(received_.mutex);
            received_.meshes[g][m->header.stamp.toNSec()] = m;
            ++received_.mesh_messages[g];
            if (!finite(*m)) ++received_.non_finite;
          }));
      subs_.push_back(nh_.subscribe<visualization_msgs::Marker>(
          "/hood_cloth/" + g + "/marker", 100,
          [this, g](const visualization_msgs::Marker::ConstPtr& m) {
            std::lock_guard<std::mutex> lock(received_.mutex);
            received_.markers[g][m->header.stamp.toNSec()] = m;
          }));
      subs_.push_back(nh_.subscribe<sensor_msgs::PointCloud2>(
          "/hood_cloth/" + g + "/points", 10,
          [this, g](const sensor_msgs::PointCloud2::ConstPtr& m) {
            std::lock_guard<std::mutex> lock(received_.mutex);
            received_.clouds[g] = m;
          }));
    }
  }
  void unsubscribe_outputs() { subs_.clear(); }

  // Waits until `done` holds (polled), at most `seconds` of wall time.
  static bool wait_for(const std::function<bool()>& done, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end && ros::ok()) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return done();
  }

  // The node is up and reads our inputs (it subscribes only while its outputs have readers).
  bool connected() {
    return wait_for(
        [&] {
          return js_pub_.getNumSubscribers() > 0 && tf_pub_.getNumSubscribers() > 0 &&
                 reset_.exists();
        },
        60.0);
  }
  long joint_state_readers() const { return js_pub_.getNumSubscribers(); }

  void publish_tf(const std::string& child, const Isometry& pose, double t) {
    tf2_msgs::TFMessage msg;
    geometry_msgs::TransformStamped ts = tf2::eigenToTransform(pose);
    ts.header.frame_id = "world";
    ts.header.stamp = ros::Time(t);
    ts.child_frame_id = child;
    msg.transforms.push_back(ts);
    tf_pub_.publish(msg);
  }
  void publish_tf(const tf2_msgs::TFMessage& msg) { tf_pub_.publish(msg); }

  void publish_joints(double t, const std::vector<std::string>& names,
                      const std::vector<double>& positions) {
    sensor_msgs::JointState js;
    js.header.stamp = ros::Time(t);
    js.name = names;
    js.position = positions;
    js_pub_.publish(js);
  }
  void publish_joints(const sensor_msgs::JointState& js) { js_pub_.publish(js); }

  // The answer to the body frame at `t`: the mesh of every garment (and their markers), or
  // nothing within `seconds`.
  std::optional<std::map<std::string, GarmentMesh::ConstPtr>> answer(double t,
                                                                     double seconds = 10) {
    const uint64_t key = ros::Time(t).toNSec();
    std::map<std::string, GarmentMesh::ConstPtr> out;
    const bool ok = wait_for(
        [&] {
          std::lock_guard<std::mutex> lock(received_.mutex);
          for (const std::string g : kGarments) {
            if (!received_.meshes[g].count(key) || !received_.markers[g].count(key)) return false;
          }
          for (const std::string g : kGarments) out[g] = received_.meshes[g][key];
          return true;
        },
        seconds);
    if (!ok) return std::nullopt;
    return out;
  }
  visualization_msgs::Marker::ConstPtr marker(const std::string& g, double t) {
    std::lock_guard<std::mutex> lock(received_.mutex);
    const auto& m = received_.markers[g];
    const auto it = m.find(ros::Time(t).toNSec());
    return it == m.end() ? nullptr : it->second;
  }
  sensor_msgs::PointCloud2::ConstPtr cloud(const std::string& g) {
    std::lock_guard<std::mutex> lock(received_.mutex);
    return received_.clouds[g];
  }
  diagnostic_msgs::DiagnosticArray::ConstPtr diagnostics() {
    std::lock_guard<std::mutex> lock(received_.mutex);
    return received_.diagnostics;
  }
  long non_finite() {
    std::lock_guard<std::mutex> lock(received_.mutex);
    return received_.non_finite;
  }
  long mesh_messages(const std::string& g) {
    std::lock_guard<std::mutex> lock(received_.mutex);
    return received_.mesh_messages[g];
  }

  // One body frame: grippers (and optional extra frames) on tf at t and, displaced, half a
  // frame ahead (so a lookup at the latest time instead of the body's stamp would be caught),
  // the arm root at t, then the joint state. Returns the answer.
  std::map<std::string, GarmentMesh::ConstPtr> frame(
      double t, double arm_angle, const Isometry& left, const Isometry& right,
      const std::map<std::string, Isometry>& extra = {}) {
    for (const double s : {t, t + kDt / 2}) {
      const Isometry ahead = s == t ? Isometry::Identity() : translation(0, 0, 0.05);
      publish_tf("gripper_left", ahead * left, s);
      publish_tf("gripper_right", ahead * right, s);
      for (const auto& [name, pose] : extra) publish_tf(name, ahead * pose, s);
    }
    publish_tf("base", Isometry::Identity(), t);
    publish_joints(t, {"arm_joint"}, {arm_angle});
    auto a = answer(t);
    EXPECT_TRUE(a.has_value()) << "no answer to the body frame at " << t << " s";
    return a.value_or(std::map<std::string, GarmentMesh::ConstPtr>{});
  }

  bool reset() {
    Reset srv;
    return reset_.call(srv) && srv.response.success;
  }
  AttachPins::Response attach(const std::string& garment, const std::string& name,
                              const std::string& frame, std::vector<int> vertices, double radius) {
    AttachPins srv;
    srv.request.garment = garment;
    srv.request.name = name;
    srv.request.frame = frame;
    srv.request.vertices = std::move(vertices);
    srv.request.radius = radius;
    EXPECT_TRUE(attach_.call(srv));
    return srv.response;
  }
  DetachPins::Response detach(const std::string& garment, const std::string& name) {
    DetachPins srv;
    srv.request.garment = garment;
    srv.request.name = name;
    EXPECT_TRUE(detach_.call(srv));
    return srv.response;
  }
  SetMaterial::Response set_material(const std::string& garment, const Material& m) {
    SetMaterial srv;
    srv.request.garment = garment;
    srv.request.area_density = m.area_density;
    srv.request.lame_mu = m.mu;
    srv.request.lame_lambda = m.lambda;
    srv.request.bending = m.bending;
    EXPECT_TRUE(material_.call(srv));
    return srv.response;
  }

  // Sets dynamic_reconfigure knobs of ~tuning; returns the configuration the node applied.
  dynamic_reconfigure::Config tune(const std::map<std::string, double>& doubles,
                                   const std::map<std::string, std::string>& strings = {}) {
    dynamic_reconfigure::Reconfigure srv;
    for (const auto& [name, value] : doubles) {
      dynamic_reconfigure::DoubleParameter p;
      p.name = name;
      p.value = value;
      srv.request.config.doubles.push_back(p);
    }
    for (const auto& [name, value] : strings) {
      dynamic_reconfigure::StrParameter p;
      p.name = name;
      p.value = value;
      srv.request.config.strs.push_back(p);
    }
    EXPECT_TRUE(tuning_.call(srv));
    return srv.response.config;
  }

  // A fresh time for each test: later than anything before, so no test trips the reset on time
  // going backwards unless it means to.
  double fresh_time() {
    t_next_ += 100.0;
    return t_next_;
  }

 private:
  ros::NodeHandle nh_;
  ros::Publisher js_pub_, tf_pub_;
  std::vector<ros::Subscriber> subs_;
  ros::Subscriber diag_sub_;
  ros::ServiceClient reset_, attach_, detach_, material_, tuning_;
  Received received_;
  double t_next_ = 100.0;
};

Harness* harness = nullptr;

const Isometry kLeftRest = translation(0.6, 0.2, 1.4);
const Isometry kRightRest = translation(0.6, -0.2, 1.4);

TriMesh rest_mesh(const std::string& garment) {
  return load_mesh(data_dir() + "/" + garment + ".obj");
}

void expect_at_rest(const std::map<std::string, GarmentMesh::ConstPtr>& answer) {
  for (const std::string g : kGarments) {
    ASSERT_TRUE(answer.count(g));
    const Points x = to_points(*answer.at(g));
    const TriMesh rest = rest_mesh(g);
    ASSERT_EQ(x.rows(), rest.vertices.rows());
    EXPECT_LT((x - rest.vertices).cwiseAbs().maxCoeff(), 1e-6) << g << " is not at rest";
    for (const auto& v : answer.at(g)->velocities)
      EXPECT_EQ(v.x * v.x + v.y * v.y + v.z * v.z, 0.0);
  }
}

TEST(ClothNode, ConnectsToItsInputs) { ASSERT_TRUE(harness->connected()); }

TEST(ClothNode, AnswersEveryFrameOfABodyMotionBag) {
  ASSERT_TRUE(harness->reset());
  // A small body-motion bag: the arm waves and the root slides, 30 frames at the scene's dt.
  const testing::TempDir dir;
  JointMotion motion;
  motion.name = "wave";
  motion.joint_names = {"arm_joint"};
  motion.start_stamp = harness->fresh_time();
  for (int k = 0; k < 30; ++k) {
    motion.times.push_back(k * kDt);
    Eigen::VectorXd q(1);
    q[0] = 0.6 * std::sin(2 * M_PI * k / 30.0);
    motion.positions.push_back(q);
    motion.root_poses.push_back(translation(0.002 * k, 0, 0));
  }
  const std::string bag_path = dir.file("wave.bag");
  write_joint_motion_bag(bag_path, motion, "/joint_states", "world", "base");

  // Play it frame by frame: the frame's /tf, the grippers at rest, its JointState; then wait.
  rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
  std::map<uint64_t, sensor_msgs::JointState::ConstPtr> joint_states;
  std::map<uint64_t, tf2_msgs::TFMessage::ConstPtr> transforms;
  for (const auto& m : rosbag::View(bag)) {
    if (auto js = m.instantiate<sensor_msgs::JointState>())
      joint_states[js->header.stamp.toNSec()] = js;
    if (auto tf = m.instantiate<tf2_msgs::TFMessage>()) {
      transforms[tf->transforms.at(0).header.stamp.toNSec()] = tf;
    }
  }
  ASSERT_EQ(joint_states.size(), 30u);
  const BodyModel arm = BodyModel::from_urdf_file(data_dir() + "/arm.urdf");
  const int arm_link = arm.link_index("arm");
  const Isometry arm_rest =
      arm.link_poses(Eigen::VectorXd::Zero(1), Isometry::Identity())[arm_link];
  const TriMesh flag_rest = rest_mesh("flag");
  const TriMesh towel_rest = rest_mesh("towel");
  int k = 0;
  std::map<std::string, GarmentMesh::ConstPtr> last;
  for (const auto& [key, js] : joint_states) {
    const double t = js->header.stamp.toSec();
    harness->publish_tf(*transforms.at(key));
    harness->publish_tf("gripper_left", kLeftRest, t);
    harness->publish_tf("gripper_right", kRightRest, t);
    harness->publish_joints(*js);
    const auto answer = harness->answer(t);
    ASSERT_TRUE(answer.has_value()) << "no answer to bag frame " << k;
    for (const std::string g : kGarments) {
      const auto& mesh = *answer->at(g);
      EXPECT_EQ(mesh.header.stamp, js->header.stamp);
      EXPECT_EQ(mesh.header.frame_id, "world");
      EXPECT_EQ(mesh.garment_name, g);
      const TriMesh& rest = g == std::string("flag") ? flag_rest : towel_rest;
      ASSERT_EQ(mesh.vertices.size(), static_cast<size_t>(rest.num_vertices()));
      EXPECT_EQ(mesh.normals.size(), mesh.vertices.size());
      EXPECT_EQ(mesh.velocities.size(), mesh.vertices.size());
      EXPECT_EQ(mesh.triangles.size(), static_cast<size_t>(3 * rest.num_faces()));
      EXPECT_TRUE(finite(mesh));
      const auto marker = harness->marker(g, t);
      ASSERT_TRUE(marker);
      EXPECT_EQ(marker->type, visualization_msgs::Marker::TRIANGLE_LIST);
      EXPECT_EQ(marker->header.stamp, js->header.stamp);
      EXPECT_EQ(marker->header.frame_id, "world");
      EXPECT_EQ(marker->ns, g);
      EXPECT_EQ(marker->points.size(), static_cast<size_t>(3 * rest.num_faces()));
      EXPECT_EQ(marker->colors.size(), marker->points.size());
    }
    if (k == 0) expect_at_rest(*answer);
    // The flag's top row follows the arm link's forward kinematics at this frame.
    const Isometry arm_now = arm.link_poses(motion.positions[static_cast<size_t>(k)],
                                            motion.root_poses[static_cast<size_t>(k)])[arm_link];
    for (const int v : pinned("flag", "top")) {
      const Vec3 expected =
          arm_now * arm_rest.inverse() * Vec3(flag_rest.vertices.row(v).transpose());
      EXPECT_LT((vertex(*answer->at("flag"), v) - expected).norm(), 1e-6) << "frame " << k;
    }
    last = *answer;
    ++k;
  }
  // The free part of the flag moved: the simulation ran.
  const Points flag_end = to_points(*last.at("flag"));
  double moved = 0;
  const auto top = pinned("flag", "top");
  for (int v = 0; v < flag_rest.num_vertices(); ++v) {
    if (std::find(top.begin(), top.end(), v) != top.end()) continue;
    moved = std::max(moved, (flag_end.row(v) - flag_rest.vertices.row(v)).norm());
  }
  EXPECT_GT(moved, 1e-3);
  // The point cloud: every vertex with its normal.
  const auto cloud = harness->cloud("towel");
  ASSERT_TRUE(cloud);
  EXPECT_EQ(cloud->width, static_cast<uint32_t>(towel_rest.num_vertices()));
  EXPECT_EQ(cloud->height, 1u);
  ASSERT_EQ(cloud->fields.size(), 6u);
  EXPECT_EQ(cloud->fields[3].name, "normal_x");
  EXPECT_EQ(cloud->header.frame_id, "world");
}

TEST(ClothNode, TowelFollowsItsGrippersAtTheBodyStamp) {
  ASSERT_TRUE(harness->reset());
  const int kLeft = pinned("towel", "left_corner").at(0),
            kRight = pinned("towel", "right_corner").at(0);
  const double t0 = harness->fresh_time();
  const TriMesh rest = rest_mesh("towel");
  for (int k = 0; k < 40; ++k) {
    const double t = t0 + k * kDt;
    const double s = std::sin(2 * M_PI * k / 40.0);
    Isometry left = translation(0.6 + 0.1 * s, 0.2, 1.4 + 0.05 * s);
    left.linear() = Eigen::AngleAxisd(0.3 * s, Vec3::UnitZ()).toRotationMatrix();
    const Isometry right = translation(0.6 - 0.1 * s, -0.2 + 0.03 * s, 1.4);
    const auto answer = harness->frame(t, 0.0, left, right);
    ASSERT_TRUE(answer.count("towel"));
    const Vec3 want_left = left * kLeftRest.inverse() * Vec3(rest.vertices.row(kLeft).transpose());
    const Vec3 want_right =
        right * kRightRest.inverse() * Vec3(rest.vertices.row(kRight).transpose());
    EXPECT_LT((vertex(*answer.at("towel"), kLeft) - want_left).norm(), 1e-6) << "frame " << k;
    EXPECT_LT((vertex(*answer.at("towel"), kRight) - want_right).norm(), 1e-6) << "frame " << k;
  }
}

TEST(ClothNode, ResetPutsTheGarmentsAtRest) {
  ASSERT_TRUE(harness->reset());
  const double t0 = harness->fresh_time();
  std::map<std::string, GarmentMesh::ConstPtr> answer;
  for (int k = 0; k < 10; ++k) {
    answer = harness->frame(t0 + k * kDt, 0.5 * k / 10.0, translation(0.6, 0.2 + 0.01 * k, 1.4),
                            kRightRest);
  }
  ASSERT_TRUE(answer.count("towel"));
  EXPECT_GT((to_points(*answer.at("towel")) - rest_mesh("towel").vertices).cwiseAbs().maxCoeff(),
            1e-3);
  ASSERT_TRUE(harness->reset());
  expect_at_rest(harness->frame(t0 + 10 * kDt, 0.0, kLeftRest, kRightRest));
}

TEST(ClothNode, TimeGoingBackwardsResets) {
  ASSERT_TRUE(harness->reset());
  const double t0 = harness->fresh_time();
  for (int k = 0; k < 10; ++k) {
    harness->frame(t0 + k * kDt, 0.05 * k, translation(0.6, 0.2, 1.4 - 0.01 * k), kRightRest);
  }
  // A looping bag starts over: the node starts over too, from rest, and keeps answering.
  const double t1 = t0 - 5.0;
  expect_at_rest(harness->frame(t1, 0.0, kLeftRest, kRightRest));
  for (int k = 1; k < 5; ++k) harness->frame(t1 + k * kDt, 0.0, kLeftRest, kRightRest);
}

// The time and motion faults a robot's inputs have: a one-second pause (under time/max_gap,
// 2 s here) is stepped through, a longer one restarts from rest; a repeated stamp is not
// stepped or answered again; an infinite joint position is ignored like a NaN one; the grippers
// and the arm jumping absurdly far in one frame (100 m, 1000 rad) never make a published
// garment non-finite. The node keeps serving after each.
TEST(ClothNode, TimeAndMotionFaultsNeverStopTheNode) {
  ASSERT_TRUE(harness->reset());
  const long non_finite = harness->non_finite();
  double t = harness->fresh_time();
  const auto walk = [&](int frames) {
    for (int k = 0; k < frames; ++k, t += kDt) {
      harness->frame(t, 0.05 * k, translation(0.6, 0.2, 1.4 - 0.005 * k), kRightRest);
    }
  };
  walk(5);
  t += 1.0;  // a one-second gap
  const auto after_pause = harness->frame(t, 0.0, kLeftRest, kRightRest);
  ASSERT_TRUE(after_pause.count("towel"));
  EXPECT_GT(
      (to_points(*after_pause.at("towel")) - rest_mesh("towel").vertices).cwiseAbs().maxCoeff(),
      1e-6)
      << "a pause shorter than time/max_gap must not reset";
  t += kDt;
  walk(3);
  t += 3.0;  // longer than time/max_gap: from rest again
  expect_at_rest(harness->frame(t, 0.0, kLeftRest, kRightRest));
  t += kDt;
  walk(3);

  // The same stamp again: not stepped, not answered twice.
  const double last = t - kDt;
  const long before = harness->mesh_messages("towel");
  harness->publish_tf("base", Isometry::Identity(), last);
  harness->publish_joints(last, {"arm_joint"}, {0.4});
  walk(1);  // the next frame is answered once: the repeat published nothing
  EXPECT_EQ(harness->mesh_messages("towel"), before + 1);

  // An infinite joint position: that joint keeps its last value, the frame is answered.
  for (const char* side : {"gripper_left", "gripper_right"}) {
    harness->publish_tf(side, std::string(side) == "gripper_left" ? kLeftRest : kRightRest, t);
  }
  harness->publish_tf("base", Isometry::Identity(), t);
  harness->publish_joints(t, {"arm_joint"}, {std::numeric_limits<double>::infinity()});
  EXPECT_TRUE(harness->answer(t).has_value()) << "infinite joint position";
  t += kDt;

  // An absurd jump and back.
  harness->frame(t, 1000.0, translation(100.6, 0.2, 1.4), translation(100.6, -0.2, 1.4));
  t += kDt;
  walk(5);
  EXPECT_EQ(harness->non_finite(), non_finite);
}

TEST(ClothNode, DetachReleasesAndAttachGrabs) {
  ASSERT_TRUE(harness->reset());
  const int left = pinned("towel", "left_corner").at(0),
            right = pinned("towel", "right_corner").at(0);
  const Vec3 right_rest = rest_mesh("towel").vertices.row(right).transpose();
  double t = harness->fresh_time();
  const Isometry hand_start = translation(0.6, 0.2, 1.0);
  const std::map<std::string, Isometry> hand = {{"hand", hand_start}};
  std::map<std::string, GarmentMesh::ConstPtr> answer;
  for (int k = 0; k < 5; ++k, t += kDt)
    answer = harness->frame(t, 0.0, kLeftRest, kRightRest, hand);
  EXPECT_NEAR(vertex(*answer.at("towel"), left).z(), 1.4, 1e-6);

  const auto bad = harness->detach("towel", "no_such_set");
  EXPECT_FALSE(bad.success);
  EXPECT_NE(bad.message.find("no_such_set"), std::string::npos) << bad.message;
  const auto detached = harness->detach("towel", "left_corner");
  ASSERT_TRUE(detached.success) << detached.message;
  for (int k = 0; k < 30; ++k, t += kDt)
    answer = harness->frame(t, 0.0, kLeftRest, kRightRest, hand);
  // The released corner falls; the other stays in its gripper.
  EXPECT_LT(vertex(*answer.at("towel"), left).z(), 1.4 - 0.01);
  EXPECT_LT((vertex(*answer.at("towel"), right) - right_rest).norm(), 1e-6);

  // Grab the fallen corner with a new tf frame, "hand", at its current offset; lift the hand.
  EXPECT_FALSE(harness->attach("no_such_garment", "grab", "hand", {left}, 0).success);
  EXPECT_FALSE(harness->attach("towel", "grab", "hand", {}, 0).success);
  EXPECT_FALSE(harness->attach("towel", "grab", "hand", {1000}, 0).success);
  const Vec3 grabbed = vertex(*answer.at("towel"), left);
  const auto attached = harness->attach("towel", "grab", "hand", {left}, 0);
  ASSERT_TRUE(attached.success) << attached.message;
  ASSERT_EQ(attached.vertices, std::vector<int>{left});
  EXPECT_FALSE(harness->attach("towel", "grab", "hand", {1}, 0).success) << "duplicate name";
  for (int k = 1; k <= 15; ++k, t += kDt) {
    const Isometry lifted = translation(0, 0.01 * k, 0.02 * k) * hand_start;
    answer = harness->frame(t, 0.0, kLeftRest, kRightRest, {{"hand", lifted}});
    const Vec3 want = lifted * hand_start.inverse() * grabbed;
    EXPECT_LT((vertex(*answer.at("towel"), left) - want).norm(), 1e-6) << "frame " << k;
  }
  // A radius grabs every vertex near the frame's origin.
  const auto near = harness->attach("towel", "near_hand", "hand", {}, 0.5);
  EXPECT_TRUE(near.success) << near.message;
  EXPECT_FALSE(near.vertices.empty());

  // Back to the scene's pins: at rest, the left gripper's offset is the scene's own.
  ASSERT_TRUE(harness->reset());
  ASSERT_TRUE(harness->detach("towel", "grab").success);
  ASSERT_TRUE(harness->detach("towel", "near_hand").success);
  ASSERT_TRUE(harness->attach("towel", "left_corner", "gripper_left", {left}, 0).success);
  expect_at_rest(harness->frame(t, 0.0, kLeftRest, kRightRest));
}

TEST(ClothNode, SetMaterialChangesTheDrape) {
  const auto lowest_after = [](double t0) {
    std::map<std::string, GarmentMesh::ConstPtr> answer;
    for (int k = 0; k < 30; ++k) answer = harness->frame(t0 + k * kDt, 0.0, kLeftRest, kRightRest);
    return to_points(*answer.at("towel")).col(2).minCoeff();
  };
  ASSERT_TRUE(harness->reset());
  const double stiff = lowest_after(harness->fresh_time());
  Material soft;  // the scene's towel has the default material
  const Material original = soft;
  soft.mu /= 50;
  soft.lambda /= 50;
  soft.area_density *= 3;
  const auto set = harness->set_material("towel", soft);
  ASSERT_TRUE(set.success) << set.message;
  ASSERT_TRUE(harness->reset());
  const double sagging = lowest_after(harness->fresh_time());
  EXPECT_LT(sagging, stiff - 0.005) << "a softer, heavier towel hangs lower";

  Material bad = original;
  bad.mu = -1;
  const auto rejected = harness->set_material("towel", bad);
  EXPECT_FALSE(rejected.success);
  EXPECT_FALSE(rejected.message.empty());
  EXPECT_FALSE(harness->set_material("no_such_garment", original).success);
  ASSERT_TRUE(harness->set_material("towel", original).success);
  ASSERT_TRUE(harness->reset());
  EXPECT_NEAR(lowest_after(harness->fresh_time()), stiff, 1e-6) << "the original material again";
}

TEST(ClothNode, DynamicReconfigureTunesThePhysics) {
  const auto max_drift = [](double t0) {
    std::map<std::string, GarmentMesh::ConstPtr> answer;
    for (int k = 0; k < 20; ++k) answer = harness->frame(t0 + k * kDt, 0.0, kLeftRest, kRightRest);
    return (to_points(*answer.at("towel")) - rest_mesh("towel").vertices).cwiseAbs().maxCoeff();
  };
  const auto value = [](const dynamic_reconfigure::Config& c, const std::string& name) {
    for (const auto& d : c.doubles) {
      if (d.name == name) return d.value;
    }
    return std::nan("");
  };
  // Without gravity the towel at rest stays at rest; with it, it sags.
  EXPECT_DOUBLE_EQ(value(harness->tune({{"gravity", 0.0}}), "gravity"), 0.0);
  ASSERT_TRUE(harness->reset());
  EXPECT_LT(max_drift(harness->fresh_time()), 1e-5);
  EXPECT_DOUBLE_EQ(value(harness->tune({{"gravity", 9.81}}), "gravity"), 9.81);
  ASSERT_TRUE(harness->reset());
  EXPECT_GT(max_drift(harness->fresh_time()), 1e-3);
  // A material for a garment that does not exist is refused: the knobs keep their values.
  const auto refused = harness->tune({{"lame_mu", 1000.0}}, {{"material_garment", "no_such"}});
  for (const auto& p : refused.strs) {
    if (p.name == "material_garment") {
      EXPECT_EQ(p.value, "");
    }
  }
  EXPECT_DOUBLE_EQ(value(refused, "lame_mu"), Material().mu);
}

TEST(ClothNode, BadInputsAreSkippedAndNeverPublishNaN) {
  ASSERT_TRUE(harness->reset());
  double t = harness->fresh_time();
  for (int k = 0; k < 5; ++k, t += kDt) harness->frame(t, 0.1 * k, kLeftRest, kRightRest);
  const auto tf_at = [&](double s) {
    harness->publish_tf("gripper_left", kLeftRest, s);
    harness->publish_tf("gripper_right", kRightRest, s);
    harness->publish_tf("base", Isometry::Identity(), s);
  };
  // A NaN joint position: that joint keeps its last value, the frame is answered.
  tf_at(t);
  harness->publish_joints(t, {"arm_joint"}, {std::nan("")});
  EXPECT_TRUE(harness->answer(t).has_value()) << "NaN joint";
  t += kDt;
  // An unknown joint name beside a known one: ignored, answered.
  tf_at(t);
  harness->publish_joints(t, {"arm_joint", "no_such_joint"}, {0.3, 1.0});
  EXPECT_TRUE(harness->answer(t).has_value()) << "unknown joint";
  t += kDt;
  // Names and positions of different lengths: dropped, not answered.
  tf_at(t);
  harness->publish_joints(t, {"arm_joint"}, {0.3, 1.0});
  EXPECT_FALSE(harness->answer(t, 1.5).has_value()) << "malformed JointState answered";
  t += kDt;
  // No root transform at (or after) this stamp: skipped after the tf timeout.
  harness->publish_tf("gripper_left", kLeftRest, t);
  harness->publish_tf("gripper_right", kRightRest, t);
  harness->publish_joints(t, {"arm_joint"}, {0.3});
  EXPECT_FALSE(harness->answer(t, 1.5).has_value()) << "frame without root tf answered";
  t += kDt;
  // No transform for a gripper that holds the towel: skipped as well.
  harness->publish_tf("gripper_right", kRightRest, t);
  harness->publish_tf("base", Isometry::Identity(), t);
  harness->publish_joints(t, {"arm_joint"}, {0.3});
  EXPECT_FALSE(harness->answer(t, 1.5).has_value()) << "frame without gripper tf answered";
  t += kDt;
  // And it keeps serving.
  for (int k = 0; k < 5; ++k, t += kDt) harness->frame(t, 0.3, kLeftRest, kRightRest);
  EXPECT_EQ(harness->non_finite(), 0);
}

TEST(ClothNode, PublishesDiagnostics) {
  ASSERT_TRUE(Harness::wait_for([] { return harness->diagnostics() != nullptr; }, 10.0));
  const auto diagnostics = harness->diagnostics();
  bool found = false;
  for (const auto& s : diagnostics->status) {
    if (s.name.find("cloth simulation") == std::string::npos) continue;
    found = true;
    std::map<std::string, std::string> values;
    for (const auto& kv : s.values) values[kv.key] = kv.value;
    for (const char* key : {"state", "step time mean [ms]", "towel: energy [J]",
                            "towel: vertices inside the body [%]", "flag: Newton iterations",
                            "flag: contacts added by the refresh (last step)"}) {
      EXPECT_TRUE(values.count(key)) << "diagnostics lack '" << key << "'";
    }
  }
  EXPECT_TRUE(found);
}

TEST(ClothNode, ReadsItsInputOnlyWhileItsOutputsAreRead) {
  ASSERT_GT(harness->joint_state_readers(), 0);
  harness->unsubscribe_outputs();
  EXPECT_TRUE(Harness::wait_for([] { return harness->joint_state_readers() == 0; }, 10.0));
  harness->subscribe_outputs();
  EXPECT_TRUE(Harness::wait_for([] { return harness->joint_state_readers() > 0; }, 10.0));
}

// Start-up validation, in this process (each throws before advertising anything).
class StartUp : public ::testing::Test {
 protected:
  std::string error_of(const std::map<std::string, XmlRpc::XmlRpcValue>& params) {
    ros::NodeHandle pnh("/startup_check");
    pnh.deleteParam("");
    for (const auto& [key, value] : params) pnh.setParam(key, value);
    try {
      ClothNode node(ros::NodeHandle(), pnh, "startup_check");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  static XmlRpc::XmlRpcValue scene() {
    return XmlRpc::XmlRpcValue("package://hood_cloth/test/rostest/data/scene.yaml");
  }
};

TEST_F(StartUp, NetworkSolverNeedsWeights) {
  // The scene's solver is Newton (no solver.weights) and no `weights` parameter is given.
  // cloth_node_network.test runs the node with the network solver.
  const std::string e = error_of({{"scene", scene()}, {"solver", XmlRpc::XmlRpcValue("network")}});
  EXPECT_NE(e.find("/startup_check/weights"), std::string::npos) << e;
  EXPECT_NE(e.find("needs a model"), std::string::npos) << e;
}

TEST_F(StartUp, BadParametersAreNamed) {
  EXPECT_NE(error_of({}).find("scene"), std::string::npos);
  EXPECT_NE(error_of({{"scene", scene()}, {"sovler", XmlRpc::XmlRpcValue("newton")}})
                .find("sovler: unknown parameter"),
            std::string::npos);
  EXPECT_NE(
      error_of({{"scene", scene()}, {"body/input", XmlRpc::XmlRpcValue("tf")}}).find("body/input"),
      std::string::npos);
  EXPECT_NE(
      error_of({{"scene", scene()}, {"body/urdf_param", XmlRpc::XmlRpcValue("no_such_param")}})
          .find("no_such_param"),
      std::string::npos);
  EXPECT_NE(error_of({{"scene", XmlRpc::XmlRpcValue("package://hood_cloth/no/such/scene.yaml")}})
                .find("no/such/scene.yaml"),
            std::string::npos);
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_cloth_node");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  hood_cloth::Harness harness;
  hood_cloth::harness = &harness;
  const int result = RUN_ALL_TESTS();
  hood_cloth::harness = nullptr;
  return result;
}
