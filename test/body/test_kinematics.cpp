// Forward kinematics of URDF bodies against transforms computed by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "body_test_util.h"
#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

using test::expect_pose_near;

constexpr double kPi = EIGEN_PI;

Isometry make_pose(const Vec3& t, const Mat3& r = Mat3::Identity()) {
  Isometry p = Isometry::Identity();
  p.translation() = t;
  p.linear() = r;
  return p;
}

Mat3 rot(double angle, const Vec3& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

BodyModel parse(const std::string& xml, const BodyLoadOptions& options = {}) {
  return BodyModel::from_urdf_string(xml, "", "test.urdf", options);
}

// base -> shoulder (revolute z, 0.1 up) -> upper_arm -> elbow (revolute z, 0.5 along x) ->
// forearm -> tool (fixed, 0.4 along x) -> tool link.
const char* kArm = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper_arm"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="forearm"/><child link="tool"/>
    <origin xyz="0.4 0 0"/>
  </joint>
</robot>)";

TEST(Kinematics, TwoLinkArmAtNinetyDegrees) {
  const BodyModel arm = parse(kArm);
  EXPECT_EQ(arm.name(), "arm");
  EXPECT_EQ(arm.root_link(), "base");
  ASSERT_EQ(arm.joints().size(), 2u);
  EXPECT_EQ(arm.joints()[0].name, "shoulder");
  EXPECT_EQ(arm.joints()[1].name, "elbow");
  EXPECT_EQ(arm.joints()[0].type, "revolute");
  EXPECT_DOUBLE_EQ(arm.joints()[0].lower, -1.5);
  EXPECT_DOUBLE_EQ(arm.joints()[0].upper, 1.5);
  EXPECT_DOUBLE_EQ(arm.joints()[0].velocity_limit, 2.5);
  EXPECT_EQ(arm.joint_index("elbow"), 1);
  EXPECT_EQ(arm.joint_index("tool_mount"), -1);  // fixed joints take no q
  EXPECT_EQ(arm.joint_index("nope"), -1);

  const std::vector<Isometry> poses =
      arm.link_poses(Eigen::Vector2d(kPi / 2, kPi / 2), Isometry::Identity());
  ASSERT_EQ(poses.size(), 4u);
  const Vec3 z = Vec3::UnitZ();
  // Shoulder at (0, 0, 0.1) turned 90 deg; the upper arm points along +y, so the elbow sits
  // at (0, 0.5, 0.1) turned 180 deg; the forearm points along -x: tool at (-0.4, 0.5, 0.1).
  expect_pose_near(poses[arm.link_index("base")], Isometry::Identity(), 1e-12, "base");
  expect_pose_near(poses[arm.link_index("upper_arm")], make_pose({0, 0, 0.1}, rot(kPi / 2, z)),
                   1e-12, "upper_arm");
  expect_pose_near(poses[arm.link_index("forearm")], make_pose({0, 0.5, 0.1}, rot(kPi, z)), 1e-12,
                   "forearm");
  expect_pose_near(poses[arm.link_index("tool")], make_pose({-0.4, 0.5, 0.1}, rot(kPi, z)), 1e-12,
                   "tool");
}

TEST(Kinematics, ValuesBeyondTheLimitsAreNotClamped) {
  const BodyModel arm = parse(kArm);
  const auto poses = arm.link_poses(Eigen::Vector2d(kPi, 0), Isometry::Identity());
  // 180 deg although the limit is 1.5 rad: the arm points along -x.
  EXPECT_TRUE(poses[arm.link_index("tool")].translation().isApprox(Vec3(-0.9, 0, 0.1), 1e-12));
}

TEST(Kinematics, RootPoseIsApplied) {
  const BodyModel arm = parse(kArm);
  const Eigen::Vector2d q(0.3, -0.7);
  const Isometry root = make_pose({1, 2, 3}, rot(0.8, Vec3(1, 1, 0)));
  const auto at_origin = arm.link_poses(q, Isometry::Identity());
  const auto moved = arm.link_poses(q, root);
  for (size_t i = 0; i < moved.size(); ++i) {
    expect_pose_near(moved[i], root * at_origin[i], 1e-12, arm.link_names()[i]);
  }
  EXPECT_EQ(moved[0].matrix(), root.matrix()) << "the root link is placed at root exactly";
}

TEST(Kinematics, PrismaticSliderMovesAlongTheNormalisedAxis) {
  const BodyModel slider = parse(R"(<robot name="slider">
    <link name="rail"/><link name="carriage"/>
    <joint name="slide" type="prismatic">
      <parent link="rail"/><child link="carriage"/>
      <origin xyz="0.1 0.2 0.3" rpy="0 0 1.5707963267948966"/>
      <axis xyz="2 0 0"/>
      <limit lower="0" upper="0.5" effort="1" velocity="0.2"/>
    </joint></robot>)");
  ASSERT_EQ(slider.joints().size(), 1u);
  EXPECT_EQ(slider.joints()[0].type, "prismatic");
  EXPECT_DOUBLE_EQ(slider.joints()[0].upper, 0.5);
  Eigen::VectorXd q(1);
  q << 0.25;
  const auto poses = slider.link_poses(q, Isometry::Identity());
  // The axis is x of the joint frame, which is turned 90 deg about z: motion along world +y,
  // by 0.25 m (not 0.5: the axis is normalised).
  expect_pose_near(poses[1], make_pose({0.1, 0.45, 0.3}, rot(kPi / 2, Vec3::UnitZ())), 1e-12,
                   "carriage");
}

TEST(Kinematics, ContinuousJointHasInfiniteLimitsAndWraps) {
  const BodyModel wheel = parse(R"(<robot name="wheel">
    <link name="hub"/><link name="rim"/>
    <joint name="spin" type="continuous">
      <parent link="hub"/><child link="rim"/>
      <axis xyz="0 1 0"/>
    </joint></robot>)");
  ASSERT_EQ(wheel.joints().size(), 1u);
  EXPECT_EQ(wheel.joints()[0].type, "continuous");
  EXPECT_TRUE(std::isinf(wheel.joints()[0].lower) && wheel.joints()[0].lower < 0);
  EXPECT_TRUE(std::isinf(wheel.joints()[0].upper) && wheel.joints()[0].upper > 0);
  EXPECT_EQ(wheel.joints()[0].velocity_limit, 0);
  Eigen::VectorXd a(1), b(1);
  a << 0.4;
  b << 0.4 + 4 * kPi;
  expect_pose_near(wheel.link_poses(a, Isometry::Identity())[1],
                   wheel.link_poses(b, Isometry::Identity())[1], 1e-12, "two turns later");
  expect_pose_near(wheel.link_poses(a, Isometry::Identity())[1],
                   make_pose(Vec3::Zero(), rot(0.4, Vec3::UnitY())), 1e-12, "rim");
}

// A chain of three joints with offsets and rpy origins (urdf: R = Rz(yaw) Ry(pitch) Rx(roll)),
// one of each movable type, and a fixed one.
TEST(Kinematics, ChainOfThreeWithRpyOrigins) {
  const BodyModel chain = parse(R"(<robot name="chain">
    <link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/>
    <joint name="j1" type="revolute">
      <parent link="l0"/><child link="l1"/>
      <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/>
      <axis xyz="1 0 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/>
    </joint>
    <joint name="j2" type="prismatic">
      <parent link="l1"/><child link="l2"/>
      <origin xyz="0 1 0" rpy="1.5707963267948966 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/>
    </joint>
    <joint name="j3" type="continuous">
      <parent link="l2"/><child link="l3"/>
      <origin xyz="0.2 -0.1 0.3" rpy="0.3 -0.4 0.5"/>
      <axis xyz="0 1 1"/>
    </joint></robot>)");
  ASSERT_EQ(chain.link_names(), (std::vector<std::string>{"l0", "l1", "l2", "l3"}));
  const Eigen::Vector3d q(kPi / 2, 0.5, 0.7);
  const auto poses = chain.link_poses(q, Isometry::Identity());

  // By hand for l1 and l2. l1: origin (1,0,0), yaw 90 deg, then 90 deg about its x (= world y):
  // x1 = world y, y1 = world z, z1 = world x.
  Mat3 r1;
  r1.col(0) = Vec3::UnitY();
  r1.col(1) = Vec3::UnitZ();
  r1.col(2) = Vec3::UnitX();
  expect_pose_near(poses[1], make_pose({1, 0, 0}, r1), 1e-12, "l1");
  // l2: 1 m along y1 (world z) -> (1, 0, 1); roll 90 deg about x1; then 0.5 m along the new z,
  // which is -y1 = world -z: (1, 0, 0.5).
  const Mat3 r2 = r1 * rot(kPi / 2, Vec3::UnitX());
  EXPECT_TRUE(r2.col(2).isApprox(-Vec3::UnitZ(), 1e-12));
  expect_pose_near(poses[2], make_pose({1, 0, 0.5}, r2), 1e-12, "l2");
  // l3 from the URDF convention spelled out with angle-axis products.
  const Mat3 rpy3 = rot(0.5, Vec3::UnitZ()) * rot(-0.4, Vec3::UnitY()) * rot(0.3, Vec3::UnitX());
  const Isometry l3 =
      poses[2] * make_pose({0.2, -0.1, 0.3}, rpy3) * make_pose(Vec3::Zero(), rot(0.7, {0, 1, 1}));
  expect_pose_near(poses[3], l3, 1e-12, "l3");
}

TEST(Kinematics, BranchesAreTopologicallyOrdered) {
  const BodyModel tree = parse(R"(<robot name="tree">
    <link name="leaf_b"/><link name="mid"/><link name="leaf_a"/><link name="trunk"/>
    <joint name="c" type="fixed"><parent link="mid"/><child link="leaf_b"/></joint>
    <joint name="b" type="continuous"><parent link="mid"/><child link="leaf_a"/></joint>
    <joint name="a" type="continuous"><parent link="trunk"/><child link="mid"/></joint>
  </robot>)");
  EXPECT_EQ(tree.root_link(), "trunk");
  const auto& names = tree.link_names();
  ASSERT_EQ(names.size(), 4u);
  EXPECT_LT(tree.link_index("trunk"), tree.link_index("mid"));
  EXPECT_LT(tree.link_index("mid"), tree.link_index("leaf_a"));
  EXPECT_LT(tree.link_index("mid"), tree.link_index("leaf_b"));
  EXPECT_EQ(tree.link_index("nope"), -1);
  // Movable joints follow the order of their child links.
  ASSERT_EQ(tree.joints().size(), 2u);
  EXPECT_EQ(tree.joints()[0].name, "a");
  EXPECT_EQ(tree.joints()[1].name, "b");
}

TEST(Kinematics, PoseMovesEveryVertexWithItsLinkWithoutReallocating) {
  const BodyModel arm = parse(R"(<robot name="arm">
    <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
    <link name="empty"/>
    <link name="forearm">
      <collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.1 0.1"/></geometry></collision>
    </link>
    <joint name="j0" type="fixed"><parent link="base"/><child link="empty"/></joint>
    <joint name="elbow" type="revolute">
      <parent link="empty"/><child link="forearm"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
      <limit lower="-2" upper="2" effort="1" velocity="1"/>
    </joint></robot>)");
  ASSERT_EQ(arm.num_vertices(), 16);
  EXPECT_EQ(arm.faces().rows(), 24);
  EXPECT_TRUE(test::closed_and_oriented(arm.faces()));
  const int forearm = arm.link_index("forearm");
  EXPECT_EQ(std::count(arm.vertex_link().begin(), arm.vertex_link().end(), forearm), 8);
  EXPECT_EQ(std::count(arm.vertex_link().begin(), arm.vertex_link().end(), 0), 8);

  Eigen::VectorXd q(1);
  q << kPi / 2;
  const Isometry root = make_pose({0, 0, 1});
  Points x;
  arm.pose(q, root, x);
  ASSERT_EQ(x.rows(), 16);
  const auto poses = arm.link_poses(q, root);
  for (int v = 0; v < arm.num_vertices(); ++v) {
    const Vec3 expected = poses[arm.vertex_link()[v]] * Vec3(arm.local_vertices().row(v));
    EXPECT_TRUE(Vec3(x.row(v)).isApprox(expected, 1e-12)) << "vertex " << v;
  }
  // The forearm box, turned 90 deg about z at (0, 0, 1.3), spans y in [0, 0.5].
  double ymin = 1e9, ymax = -1e9;
  for (int v = 0; v < 16; ++v) {
    if (arm.vertex_link()[v] != forearm) continue;
    ymin = std::min(ymin, x(v, 1));
    ymax = std::max(ymax, x(v, 1));
    EXPECT_NEAR(std::abs(x(v, 0)), 0.05, 1e-12);
    EXPECT_NEAR(std::abs(x(v, 2) - 1.3), 0.05, 1e-12);
  }
  EXPECT_NEAR(ymin, 0, 1e-12);
  EXPECT_NEAR(ymax, 0.5, 1e-12);

  const double* data = x.data();
  q << -0.3;
  arm.pose(q, root, x);
  EXPECT_EQ(x.data(), data) << "pose() reallocated a buffer of the right size";
  const auto poses2 = arm.link_poses(q, root);
  const Vec3 v15 = poses2[arm.vertex_link()[15]] * Vec3(arm.local_vertices().row(15));
  EXPECT_TRUE(Vec3(x.row(15)).isApprox(v15, 1e-12));

  std::vector<Isometry> buffer;
  arm.link_poses(q, root, buffer);
  const Isometry* frames = buffer.data();
  arm.link_poses(q, root, buffer);
  EXPECT_EQ(buffer.data(), frames);
}

TEST(Kinematics, BadJointVectorsAreRejectedByName) {
  const BodyModel arm = parse(kArm);
  try {
    arm.link_poses(Eigen::Vector3d(0, 0, 0), Isometry::Identity());
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("q has 3 values, expected 2"), std::string::npos)
        << e.what();
  }
  try {
    Points x;
    arm.pose(Eigen::Vector2d(0, NAN), Isometry::Identity(), x);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'elbow'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(arm.link_poses(Eigen::Vector2d(INFINITY, 0), Isometry::Identity()), Error);
  Isometry bad = Isometry::Identity();
  bad.translation().x() = NAN;
  EXPECT_THROW(arm.link_poses(Eigen::Vector2d(0, 0), bad), Error);
}

}  // namespace
}  // namespace hood_cloth
