#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/JointState.h>

#include <filesystem>

#include "../common/temp_dir.h"
#include "hood_cloth/ros/bag_io.h"

namespace hood_cloth {
namespace {

using testing::TempDir;

JointMotion make_motion() {
  JointMotion m;
  m.name = "wave";
  m.start_stamp = 100.0;
  m.joint_names = {"a", "b"};
  for (int i = 0; i < 10; ++i) {
    const double t = i / 30.0;
    m.times.push_back(t);
    m.positions.push_back(Eigen::Vector2d(std::sin(t), -t));
    Isometry root = Isometry::Identity();
    root.translation() = Vec3(t, 0, 1);
    root.linear() = Eigen::AngleAxisd(t, Vec3::UnitZ()).toRotationMatrix();
    m.root_poses.push_back(root);
  }
  return m;
}

TEST(BagIo, JointMotionRoundTripReordersJoints) {
  TempDir dir;
  const auto motion = make_motion();
  const auto path = dir.file("m.bag");
  write_joint_motion_bag(path, motion, "/joint_states", "world", "pelvis");
  const auto back = read_joint_motion_bag(path, "/joint_states", {"b", "a"}, "world", "pelvis",
                                          Isometry::Identity());
  ASSERT_EQ(back.num_frames(), motion.num_frames());
  EXPECT_NEAR(back.start_stamp, 100.0, 1e-9);
  EXPECT_NEAR(back.rate_hz, 30.0, 1e-6);
  for (int i = 0; i < motion.num_frames(); ++i) {
    EXPECT_NEAR(back.times[i], motion.times[i], 1e-8);
    EXPECT_NEAR(back.positions[i][0], motion.positions[i][1], 1e-12);
    EXPECT_NEAR(back.positions[i][1], motion.positions[i][0], 1e-12);
    EXPECT_TRUE(back.root_poses[i].isApprox(motion.root_poses[i], 1e-9));
  }
}

TEST(BagIo, JointMotionErrorsNameTheBag) {
  TempDir dir;
  const auto path = dir.file("m.bag");
  write_joint_motion_bag(path, make_motion(), "/joint_states", "world", "pelvis");
  auto message = [&](auto&& fn) {
    try {
      fn();
    } catch (const BagError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto m = message([&] {
    read_joint_motion_bag(path, "/joint_states", {"a", "c"}, "world", "pelvis",
                          Isometry::Identity());
  });
  EXPECT_NE(m.find(path), std::string::npos);
  EXPECT_NE(m.find("lacks joint 'c'"), std::string::npos) << m;
  m = message([&] {
    read_joint_motion_bag(path, "/other", {"a"}, "world", "pelvis", Isometry::Identity());
  });
  EXPECT_NE(m.find("no messages on /other"), std::string::npos) << m;
  m = message([&] {
    read_joint_motion_bag(dir.file("absent.bag"), "/j", {"a"}, "world", "p", Isometry::Identity());
  });
  EXPECT_NE(m.find("bag not found"), std::string::npos) << m;
  const auto junk = dir.write("junk.bag", "this is not a bag");
  m = message(
      [&] { read_joint_motion_bag(junk, "/j", {"a"}, "world", "p", Isometry::Identity()); });
  EXPECT_NE(m.find("not a readable bag"), std::string::npos) << m;

  // Stamps going backwards and NaN positions.
  const auto bad = dir.file("bad.bag");
  {
    rosbag::Bag bag(bad, rosbag::bagmode::Write);
    sensor_msgs::JointState js;
    js.name = {"a"};
    js.position = {0.0};
    js.header.stamp = ros::Time(2.0);
    bag.write("/joint_states", js.header.stamp, js);
    js.header.stamp = ros::Time(1.0);
    bag.write("/joint_states", ros::Time(2.5), js);
  }
  m = message([&] {
    read_joint_motion_bag(bad, "/joint_states", {"a"}, "world", "p", Isometry::Identity());
  });
  EXPECT_NE(m.find("stamps do not increase"), std::string::npos) << m;
  const auto nan = dir.file("nan.bag");
  {
    rosbag::Bag bag(nan, rosbag::bagmode::Write);
    sensor_msgs::JointState js;
    js.name = {"a"};
    js.position = {std::nan("")};
    js.header.stamp = ros::Time(2.0);
    bag.write("/joint_states", js.header.stamp, js);
  }
  m = message([&] {
    read_joint_motion_bag(nan, "/joint_states", {"a"}, "world", "p", Isometry::Identity());
  });
  EXPECT_NE(m.find("joint 'a' is not finite"), std::string::npos) << m;
}

TEST(BagIo, FrameMotionRoundTrip) {
  TempDir dir;
  FrameMotion fm;
  fm.name = "grippers";
  fm.start_stamp = 5.0;
  fm.frame_names = {"left", "right"};
  fm.poses.resize(2);
  for (int i = 0; i < 5; ++i) {
    fm.times.push_back(i * 0.1);
    for (int f = 0; f < 2; ++f) {
      Isometry p = Isometry::Identity();
      p.translation() = Vec3(f, i * 0.01, 1);
      fm.poses[f].push_back(p);
    }
  }
  const auto path = dir.file("f.bag");
  write_frame_motion_bag(path, fm, "world");
  const auto back = read_frame_motion_bag(path, "world", {"right", "left"});
  ASSERT_EQ(back.num_frames(), 5);
  EXPECT_TRUE(back.poses[0][3].isApprox(fm.poses[1][3], 1e-12));
  EXPECT_TRUE(back.poses[1][4].isApprox(fm.poses[0][4], 1e-12));
  EXPECT_THROW(read_frame_motion_bag(path, "world", {"middle"}), BagError);
}

TEST(BagIo, GarmentWriterIsAtomic) {
  TempDir dir;
  const auto path = dir.file("out.bag");
  Points x(3, 3);
  x << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Triangles f(1, 3);
  f << 0, 1, 2;
  {
    GarmentBagWriter w(path, "world");
    w.write(1.5, "towel", x, Points::Zero(3, 3), f);
    EXPECT_FALSE(std::filesystem::exists(path));  // only the temporary file exists until close()
  }
  EXPECT_FALSE(std::filesystem::exists(path));  // abandoned writer leaves nothing behind
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  GarmentBagWriter w(path, "world");
  w.write(1.5, "towel", x, Points::Zero(3, 3), f);
  w.write(1.6, "towel", x * 2.0, Points::Zero(3, 3), f);
  w.close();
  const auto frames = read_garment_bag(path);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_NEAR(frames[1].stamp, 1.6, 1e-9);
  EXPECT_EQ(frames[0].garment, "towel");
  EXPECT_TRUE(frames[1].vertices.isApprox(x * 2.0));
  EXPECT_EQ(frames[1].faces, f);
}

}  // namespace
}  // namespace hood_cloth
