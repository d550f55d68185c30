// BVH parsing: hierarchy, offsets, channel orders, end sites, transforms; precise errors for
// malformed files; the bundled CMU clips.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "mocap_test_util.h"

namespace hood_cloth {
namespace {

constexpr double kPi = 3.14159265358979323846;
using mocap_test::arm_bvh;

// The message of the BvhError that parsing `text` (as "bad.bvh") throws, or "" if none.
std::string parse_error(const std::string& text) {
  try {
    parse_bvh(text, "bad.bvh");
  } catch (const BvhError& e) {
    return e.what();
  }
  return "";
}

TEST(Bvh, HierarchyOffsetsChannelsAndEndSites) {
  const BvhClip clip = parse_bvh(arm_bvh({std::vector<double>(12, 0.0)}), "arm.bvh");
  ASSERT_EQ(clip.joints.size(), 4u);
  EXPECT_EQ(clip.joints[0].name, "Hips");
  EXPECT_EQ(clip.joints[1].name, "Shoulder");
  EXPECT_EQ(clip.joints[2].name, "Elbow");
  EXPECT_EQ(clip.joints[3].name, "Elbow_End");
  EXPECT_TRUE(clip.joints[3].end_site);
  EXPECT_TRUE(clip.joints[3].channels.empty());
  EXPECT_EQ(clip.joints[0].parent, -1);
  EXPECT_EQ(clip.joints[1].parent, 0);
  EXPECT_EQ(clip.joints[3].parent, 2);
  EXPECT_EQ(clip.joints[2].offset, Vec3(0, -30, 0));
  EXPECT_EQ(clip.joints[3].offset, Vec3(0, -25, 0));
  EXPECT_EQ(clip.joints[2].line, 10);
  ASSERT_EQ(clip.joints[0].channels.size(), 6u);
  EXPECT_EQ(clip.joints[0].channels[3], BvhChannel::kZrotation);
  EXPECT_EQ(clip.joints[0].channels[4], BvhChannel::kXrotation);
  EXPECT_STREQ(bvh_channel_name(clip.joints[0].channels[5]), "Yrotation");
  EXPECT_EQ(clip.joints[1].first_channel, 6);
  EXPECT_EQ(clip.joints[2].first_channel, 9);
  EXPECT_EQ(clip.num_channels(), 12);
  EXPECT_EQ(clip.num_frames(), 1);
  EXPECT_NEAR(clip.rate_hz(), 120.0, 1e-4);  // the frame time has 9 decimals
  EXPECT_EQ(clip.joint_index("Elbow"), 2);
  EXPECT_EQ(clip.joint_index("Knee"), -1);
}

TEST(Bvh, ChannelOrderComposesRotationsAsListed) {
  // Root rotations Z=30, X=40, Y=50 degrees: R = Rz * Rx * Ry (the listed order).
  const BvhClip clip = parse_bvh(arm_bvh({{1, 2, 3, 30, 40, 50, 0, 0, 0, 0, 0, 0}}), "order.bvh");
  const Isometry t = clip.local_transform(0, 0);
  const double d = kPi / 180;
  const Mat3 expected =
      (Eigen::AngleAxisd(30 * d, Vec3::UnitZ()) * Eigen::AngleAxisd(40 * d, Vec3::UnitX()) *
       Eigen::AngleAxisd(50 * d, Vec3::UnitY()))
          .toRotationMatrix();
  EXPECT_TRUE(t.linear().isApprox(expected, 1e-12));
  EXPECT_TRUE(t.translation().isApprox(Vec3(1, 2, 3), 1e-12));
  // Another order of the same angles is a different rotation: the order is kept.
  const Mat3 xyz =
      (Eigen::AngleAxisd(40 * d, Vec3::UnitX()) * Eigen::AngleAxisd(50 * d, Vec3::UnitY()) *
       Eigen::AngleAxisd(30 * d, Vec3::UnitZ()))
          .toRotationMatrix();
  EXPECT_FALSE(t.linear().isApprox(xyz, 1e-3));
}

TEST(Bvh, WorldTransformsChainOffsetsAndRotations) {
  // Elbow bent 90 degrees about X: the end site swings from below the elbow to -Z.
  const BvhClip clip = parse_bvh(arm_bvh({{5, 100, 0, 0, 0, 0, 0, 0, 0, 0, 90, 0}}), "fk.bvh");
  std::vector<Isometry> world;
  clip.world_transforms(0, world);
  EXPECT_TRUE(world[1].translation().isApprox(Vec3(5, 110, 0), 1e-12));
  EXPECT_TRUE(world[2].translation().isApprox(Vec3(5, 80, 0), 1e-12));
  EXPECT_TRUE(world[3].translation().isApprox(Vec3(5, 80, -25), 1e-9));
  // Rest pose: offsets only.
  clip.world_transforms(-1, world);
  EXPECT_TRUE(world[3].translation().isApprox(Vec3(0, -45, 0), 1e-12));
  EXPECT_THROW(clip.local_transform(0, 1), BvhError);
  EXPECT_THROW(clip.local_transform(7, 0), BvhError);
}

TEST(Bvh, ToleratesCrlfBlankLinesAndBraceSpacing) {
  std::string text = arm_bvh({std::vector<double>(12, 1.0), std::vector<double>(12, 2.0)});
  std::string crlf;
  for (const char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  crlf += "\r\n\r\n";
  const BvhClip clip = parse_bvh(crlf, "crlf.bvh");
  EXPECT_EQ(clip.num_frames(), 2);
  EXPECT_EQ(clip.values(1, 11), 2.0);
  // Braces written against names.
  const BvhClip tight = parse_bvh(
      "HIERARCHY ROOT A{ OFFSET 0 0 0 CHANNELS 1 Xrotation End Site{ OFFSET 0 1 0 }}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.5\n+7.5\n",
      "tight.bvh");
  EXPECT_EQ(tight.joints.size(), 2u);
  EXPECT_EQ(tight.values(0, 0), 7.5);
}

TEST(Bvh, MalformedFilesNameFileAndLine) {
  const std::string good = arm_bvh({std::vector<double>(12, 0.0), std::vector<double>(12, 0.0)});
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      // Missing channels: the Elbow's CHANNELS line removed.
      {replace("      CHANNELS 3 Zrotation Xrotation Yrotation\n", ""),
       "bad.bvh:10: joint 'Elbow' has no CHANNELS"},
      // A CHANNELS count that its names do not fill.
      {replace("CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT",
               "CHANNELS 3 Zrotation Xrotation\n    JOINT"),
       "bad.bvh:10: CHANNELS of joint 'Shoulder' (line 9) says 3 but lists 2"},
      {replace("Zrotation Xrotation Yrotation\n      End",
               "Zrotation Wrotation Yrotation\n      End"),
       "bad.bvh:13: CHANNELS of joint 'Elbow': unknown channel 'Wrotation'"},
      {replace("OFFSET 0 10 0", "OFFSET 0 ten 0"),
       "bad.bvh:8: OFFSET of joint 'Shoulder': expected a number, found 'ten'"},
      // Wrong frame counts, both ways.
      {replace("Frames: 2", "Frames: 3"),
       "bad.bvh:25: the file ends after 2 frame lines, but 'Frames: 3' (line 22) declares 3"},
      {replace("Frames: 2", "Frames: 1"),
       "bad.bvh:25: more frame lines than 'Frames: 1' (line 22) declares"},
      // A frame line with a value too few, and a non-numeric value.
      {good.substr(0, good.rfind("0\n")) + "\n", "bad.bvh:25: frame 1 has 11 values, expected 12"},
      {good.substr(0, good.rfind("0\n")) + "x\n",
       "bad.bvh:25: frame 1, value 12: 'x' is not a number"},
      {replace("0 0 0 0 0 0 0 0 0 0 0 0\n", "0 0 nan 0 0 0 0 0 0 0 0 0\n"),
       "bad.bvh:24: frame 0, value 3: 'nan' is not finite"},
      // A hierarchy cut off inside the Elbow.
      {good.substr(0, good.find("      End Site")),
       "bad.bvh:13: the file ends inside joint 'Elbow' (opened at line 10): the hierarchy is "
       "truncated"},
      {replace("JOINT Elbow", "JOINT Shoulder"),
       "bad.bvh:10: joint name 'Shoulder' is already used at line 6"},
      {replace("Frame Time: 0.008333333", "Frame Time: 0"), "bad.bvh:23: Frame Time must be > 0 s"},
      {replace("MOTION", "MOTOIN"),
       "bad.bvh:21: expected MOTION after the hierarchy, found 'MOTOIN'"},
      {replace("HIERARCHY", "HIERARCHIE"), "bad.bvh:1: expected HIERARCHY"},
      {replace("OFFSET 0 0 0\n  CHANNELS 6", "OFFSET 0 0 0\n  CHANNELS 7"),
       "bad.bvh:5: CHANNELS of joint 'Hips': expected a channel count 0 to 6, found '7'"},
      {replace("      End Site\n      {\n        OFFSET 0 -25 0\n      }\n", "      Foo\n"),
       "bad.bvh:14: unexpected 'Foo' in joint 'Elbow'"},
  };
  for (const Case& c : cases) {
    const std::string message = parse_error(c.text);
    EXPECT_EQ(message.rfind(c.expected, 0), 0u)
        << "expected a message starting with\n  " << c.expected << "\ngot\n  " << message;
  }
  EXPECT_EQ(parse_error(good), "");
}

TEST(Bvh, UnreadableFileIsNamed) {
  try {
    read_bvh("/nonexistent/clip.bvh");
    FAIL() << "no error";
  } catch (const BvhError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/clip.bvh: cannot open the BVH file");
  }
  const testing::TempDir dir;
  const std::string path = dir.write("x.bvh", "HIERARCHY\nROOT A\n{\n");
  try {
    read_bvh(path);
    FAIL() << "no error";
  } catch (const BvhError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":3: the file ends inside joint 'A'", 0), 0u)
        << e.what();
  }
}

TEST(Bvh, BundledCmuClipsParse) {
  for (const auto& [file, frames] :
       {std::pair<std::string, int>{"cmu_131_01_walk.bvh", 995}, {"cmu_131_02_walk.bvh", 1248}}) {
    const BvhClip clip = read_bvh(mocap_test::source_file("data/mocap/" + file));
    EXPECT_EQ(clip.num_frames(), frames) << file;
    EXPECT_EQ(clip.num_channels(), 96) << file;
    EXPECT_EQ(clip.joints.size(), 38u) << file;  // 31 joints and 7 end sites
    EXPECT_NEAR(clip.frame_time, 1.0 / 120, 1e-6) << file;
    EXPECT_EQ(clip.joints.front().name, "Hips");
    EXPECT_EQ(clip.joints.front().channels.size(), 6u);
    // The shoulders list their rotations in another order than the hips.
    const BvhJoint& shoulder = clip.joints[static_cast<size_t>(clip.joint_index("LeftShoulder"))];
    EXPECT_EQ(shoulder.channels[1], BvhChannel::kXrotation);
    EXPECT_GE(clip.joint_index("Head_End"), 0);
    // Metres, Y up: the hips about 0.95 m above the floor in the first frame.
    std::vector<Isometry> world;
    clip.world_transforms(0, world);
    EXPECT_NEAR(world[0].translation().y(), 0.95, 0.05) << file;
  }
}

}  // namespace
}  // namespace hood_cloth
