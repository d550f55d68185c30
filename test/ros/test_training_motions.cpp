#include <gtest/gtest.h>

#include <string>

#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/body/resource.h"
#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/ros/training_motions.h"

namespace hood_cloth {
namespace {

const std::string kConfig = std::string(HOOD_SOURCE_DIR) + "/config/train/default.yaml";

TEST(TrainingMotions, ReadsTheBundledBagsInTheMannequinsJointOrder) {
  const auto motions = read_training_motions(
      {"package://hood_cloth/data/motions/train/cmu_131_01_walk.bag"},
      {"../../data/motions/held_out/jumping_jacks.bag"}, kConfig);  // relative to the config
  ASSERT_EQ(motions.size(), 2u);
  EXPECT_EQ(motions[0].name, "cmu_131_01_walk");
  EXPECT_FALSE(motions[0].held_out);
  EXPECT_EQ(motions[1].name, "jumping_jacks");
  EXPECT_TRUE(motions[1].held_out);
  const auto mannequin = assets::make_mannequin();
  for (const JointMotion& m : motions) {
    ASSERT_GT(m.num_frames(), 30);
    EXPECT_NO_THROW(m.validate());
    ASSERT_EQ(m.joint_names.size(), mannequin.joints.size());
    for (size_t j = 0; j < m.joint_names.size(); ++j) {
      EXPECT_EQ(m.joint_names[j], mannequin.joints[j].name);
    }
    EXPECT_NEAR(m.times[1] - m.times[0], 1.0 / 30, 1e-6);
  }
  // The walk moves its root; the pelvis stays near standing height.
  const JointMotion& walk = motions[0];
  EXPECT_GT((walk.root_poses.back().translation() - walk.root_poses.front().translation()).norm(),
            0.3);
  EXPECT_NEAR(walk.root_poses.front().translation().z(), 0.95, 0.15);
}

TEST(TrainingMotions, MissingOrBrokenBagsAreNamed) {
  try {
    read_training_motions({"package://hood_cloth/data/motions/train/nope.bag"}, {}, kConfig);
    FAIL();
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.bag"), std::string::npos) << e.what();
  }
  // A bag without joint states (the gripper frames only).
  try {
    read_training_motions({"package://hood_cloth/data/motions/towel_grippers.bag"}, {}, kConfig);
    FAIL();
  } catch (const BagError& e) {
    EXPECT_NE(std::string(e.what()).find("towel_grippers.bag"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
