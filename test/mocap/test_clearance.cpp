// Body self-contact removal after retargeting: an arm that swings into the torso is turned out
// by the least smoothed angle that keeps it `margin` outside, and left alone where it is clear.
#include <gtest/gtest.h>

#include <cmath>

#include "../common/temp_dir.h"
#include "hood_cloth/mocap/clearance.h"
#include "hood_cloth/mocap/retarget.h"

namespace hood_cloth {
namespace {

// A 0.3 m cube-ish torso (0.3 x 0.3 x 0.6, centred on its frame) and a 0.06 x 0.06 x 0.4 arm
// hanging from a shoulder at (0, 0.2, 0.25) that turns about x: at 0 the arm's inner face is 2 cm
// from the torso's side, positive angles swing it out (+y), negative ones into the torso.
constexpr const char* kUrdf = R"(<robot name="arm_and_torso">
  <link name="torso"><collision><geometry><box size="0.3 0.3 0.6"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0 0 -0.2"/>
    <geometry><box size="0.06 0.06 0.4"/></geometry></collision></link>
  <joint name="shoulder" type="revolute"><parent link="torso"/><child link="arm"/>
    <origin xyz="0 0.2 0.25"/><axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="LIMIT" effort="1" velocity="5"/></joint>
</robot>)";

BodyModel arm_and_torso(const testing::TempDir& dir, double upper = 2.0) {
  std::string urdf = kUrdf;
  urdf.replace(urdf.find("LIMIT"), 5, std::to_string(upper));
  return BodyModel::from_urdf_file(dir.write("arm.urdf", urdf));
}

// 90 frames at 30 Hz: the shoulder swings as 0.3 cos(2 pi t / 3) - 0.05, into the torso for
// about half of each period.
JointMotion swing() {
  JointMotion m;
  m.name = "swing";
  m.joint_names = {"shoulder"};
  for (int i = 0; i < 90; ++i) {
    const double t = i / 30.0;
    m.times.push_back(t);
    m.positions.push_back(Eigen::VectorXd::Constant(1, 0.3 * std::cos(2 * M_PI * t / 3) - 0.05));
    m.root_poses.push_back(Isometry::Identity());
  }
  return m;
}

ClearanceConfig arm_rule() {
  ClearanceConfig c;
  c.margin = 0.01;
  c.smoothing = 0.2;
  c.rules.push_back({"shoulder", 1.0, {"arm"}, {"torso"}, 0});
  return c;
}

double clearance_at(const BodyModel& body, double angle) {
  return link_clearance(body, {"arm"}, {"torso"}, Eigen::VectorXd::Constant(1, angle),
                        Isometry::Identity());
}

TEST(Clearance, SignedDistanceOfTheArmToTheTorso) {
  testing::TempDir dir;
  const BodyModel body = arm_and_torso(dir);
  EXPECT_NEAR(clearance_at(body, 0.0), 0.02, 1e-9);  // inner face 2 cm from the torso's side
  EXPECT_GT(clearance_at(body, 0.3), 0.02);
  // Turned in by 0.3 rad: the arm's inner bottom corner (y = 0.17 - 0.4 sin 0.3, z = 0.25 - 0.4
  // cos 0.3 - ...) is well inside the torso's side at y = 0.15.
  EXPECT_LT(clearance_at(body, -0.3), -0.05);
  EXPECT_THROW(
      link_clearance(body, {"leg"}, {"torso"}, Eigen::VectorXd::Zero(1), Isometry::Identity()),
      Error);
}

TEST(Clearance, TurnsTheArmOutOnlyWhereItIsTooCloseAndSmoothly) {
  testing::TempDir dir;
  const BodyModel body = arm_and_torso(dir);
  const JointMotion before = swing();
  JointMotion after = before;
  const ClearanceConfig config = arm_rule();
  const std::vector<ClearanceStats> stats = keep_links_clear(body, config, after);
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_LT(stats[0].min_clearance_before, -0.05);
  EXPECT_GE(stats[0].min_clearance_after, config.margin - 1e-3);  // 1 mrad x 0.4 m arm
  EXPECT_GT(stats[0].frames_corrected, 10);
  EXPECT_LT(stats[0].frames_corrected, 90);
  double worst_jerk_before = 0, worst_jerk_after = 0;
  for (int f = 0; f < 90; ++f) {
    const double q0 = before.positions[static_cast<size_t>(f)][0];
    const double q1 = after.positions[static_cast<size_t>(f)][0];
    EXPECT_GE(q1, q0) << f;  // only ever turned out
    EXPECT_GE(clearance_at(body, q1), config.margin - 1e-3) << f;
    // Frames clear by a wide margin, and 0.2 s away from any frame that was not, are untouched.
    bool near_contact = false;
    for (int k = std::max(0, f - 12); k <= std::min(89, f + 12); ++k)
      near_contact |= clearance_at(body, before.positions[static_cast<size_t>(k)][0]) < 0.01;
    if (!near_contact) {
      EXPECT_EQ(q1, q0) << f;
    }
    if (f >= 2) {
      auto second_difference = [&](const JointMotion& m) {
        return std::abs(m.positions[static_cast<size_t>(f)][0] -
                        2 * m.positions[static_cast<size_t>(f - 1)][0] +
                        m.positions[static_cast<size_t>(f - 2)][0]);
      };
      worst_jerk_before = std::max(worst_jerk_before, second_difference(before));
      worst_jerk_after = std::max(worst_jerk_after, second_difference(after));
    }
  }
  // The smoothed correction adds no spike: the acceleration stays of the motion's own order
  // (a per-frame correction would jump by the whole correction, ~0.3 rad, in one frame).
  EXPECT_LT(worst_jerk_after, 0.05) << "before " << worst_jerk_before;
}

// An upper arm always meets the chest at the shoulder: ignore_within tests only the part of the
// link farther from its joint than that.
TEST(Clearance, IgnoreWithinTestsOnlyTheLinkFarFromItsJoint) {
  testing::TempDir dir;
  const BodyModel body = arm_and_torso(dir);
  const auto at = [&](double angle, double ignore_within) {
    return link_clearance(body, {"arm"}, {"torso"}, Eigen::VectorXd::Constant(1, angle),
                          Isometry::Identity(), ignore_within);
  };
  // Turned out by 0.2 rad the inner top edge, at the shoulder, stays 2 cm from the torso; the
  // arm's vertices 0.3 m or more down (its corners 0.4 m down, y >= 0.2 - 0.03 cos 0.2 + 0.3 sin
  // 0.2 = 0.23) are 8 cm or more away.
  EXPECT_LT(at(0.2, 0.0), 0.025);
  EXPECT_GT(at(0.2, 0.3), 0.079);
  EXPECT_THROW(at(0.0, 0.5), Error);  // no vertex of the 0.4 m arm is 0.5 m from the shoulder

  // A rule's own margin: kept 5 cm out of the torso below 0.3 m, while the config's is 1 cm.
  ClearanceConfig config = arm_rule();
  config.rules[0].ignore_within = 0.3;
  config.rules[0].margin = 0.05;
  JointMotion motion = swing();
  const std::vector<ClearanceStats> stats = keep_links_clear(body, config, motion);
  EXPECT_GE(stats[0].min_clearance_after, 0.05 - 1e-3);
  for (const auto& p : motion.positions) EXPECT_GE(at(p[0], 0.3), 0.05 - 1e-3);
  config.rules[0].ignore_within = -0.1;
  EXPECT_THROW(keep_links_clear(body, config, motion), Error);
}

TEST(Clearance, AJointLimitStopsTheCorrectionAndSaysSo) {
  testing::TempDir dir;
  const BodyModel body = arm_and_torso(dir, -0.1);  // the arm cannot turn out past -0.1 rad
  JointMotion motion = swing();
  for (auto& p : motion.positions) p[0] = std::min(p[0], -0.1);
  const std::vector<ClearanceStats> stats = keep_links_clear(body, arm_rule(), motion);
  for (const auto& p : motion.positions) EXPECT_LE(p[0], -0.1 + 1e-12);
  EXPECT_LT(stats[0].min_clearance_after, 0.01);  // the limit left it closer than the margin
  EXPECT_GT(stats[0].min_clearance_after, stats[0].min_clearance_before);
}

TEST(Clearance, BadRulesNameTheProblem) {
  testing::TempDir dir;
  const BodyModel body = arm_and_torso(dir);
  auto fails_with = [&](ClearanceConfig c, const std::string& text) {
    JointMotion m = swing();
    try {
      keep_links_clear(body, c, m);
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  ClearanceConfig c = arm_rule();
  c.rules[0].joint = "elbow";
  fails_with(c, "no movable joint 'elbow'");
  c = arm_rule();
  c.rules[0].obstacles = {"head"};
  fails_with(c, "no link 'head'");
  c = arm_rule();
  c.rules[0].direction = 0.5;
  fails_with(c, "direction must be 1 or -1");
  c = arm_rule();
  c.smoothing = -1;
  fails_with(c, "smoothing");
}

TEST(Clearance, ReadFromTheRetargetingMap) {
  const std::string head =
      "bvh: {units: 1.0, axes: {forward: z, left: x, up: y}}\n"
      "root: {link: pelvis, bvh: Hips, bvh_tip: Chest, link_tip: abdomen}\n"
      "bones: []\n";
  const RetargetMap map = RetargetMap::from_yaml_string(
      head +
          "clearance:\n  margin: 0.02\n  smoothing: 0.1\n  rules:\n"
          "    - {joint: left_shoulder_abduction, direction: -1, links: [left_hand],\n"
          "       obstacles: [pelvis, left_thigh], ignore_within: 0.12, margin: 0.03}\n",
      "test.yaml");
  ASSERT_EQ(map.clearance.rules.size(), 1u);
  EXPECT_EQ(map.clearance.margin, 0.02);
  EXPECT_EQ(map.clearance.smoothing, 0.1);
  EXPECT_EQ(map.clearance.rules[0].joint, "left_shoulder_abduction");
  EXPECT_EQ(map.clearance.rules[0].direction, -1.0);
  EXPECT_EQ(map.clearance.rules[0].obstacles.size(), 2u);
  EXPECT_EQ(map.clearance.rules[0].line, 8);
  EXPECT_EQ(map.clearance.rules[0].ignore_within, 0.12);
  EXPECT_EQ(map.clearance.rules[0].margin, 0.03);
  try {
    RetargetMap::from_yaml_string(
        head + "clearance:\n  rules:\n    - {joint: a, links: [b], obstacle: [c]}\n", "test.yaml");
    ADD_FAILURE() << "a misspelt key was accepted";
  } catch (const RetargetError& e) {
    EXPECT_NE(std::string(e.what()).find("test.yaml:6: a clearance rule: unknown key 'obstacle'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
