// The default body motions and the towel's gripper motion: rate, durations, split, limits,
// smoothness, rest at both ends, feet on the floor, the scene's determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "assets_test_util.h"
#include "hood_cloth/assets/default_scene.h"

namespace hood_cloth::assets {
namespace {

const std::vector<JointMotion>& motions() {
  static const std::vector<JointMotion> m = make_default_motions();
  return m;
}

// Largest angle (rad) of the rotation between two poses, and the distance of their origins.
double angle_between(const Isometry& a, const Isometry& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

TEST(DefaultMotions, ListRateDurationsAndSplit) {
  const std::map<std::string, bool> expected = {
      {"walk_in_place", false}, {"arm_raises", false},   {"torso_twist", false}, {"bow", false},
      {"side_stretch", false},  {"jumping_jacks", true}, {"fast_swing", true}};
  ASSERT_EQ(motions().size(), expected.size());
  const Mannequin m = make_mannequin();
  for (const auto& mo : motions()) {
    ASSERT_TRUE(expected.count(mo.name)) << mo.name;
    EXPECT_EQ(mo.held_out, expected.at(mo.name)) << mo.name;
    EXPECT_EQ(mo.rate_hz, 30.0);
    EXPECT_NO_THROW(mo.validate());
    EXPECT_EQ(mo.joint_names, m.joint_names());
    const double duration = mo.times.back() - mo.times.front();
    EXPECT_GE(duration, 5.0) << mo.name;
    EXPECT_LE(duration, 20.0) << mo.name;
    EXPECT_EQ(mo.times.front(), 0.0);
    for (size_t i = 1; i < mo.times.size(); ++i) {
      EXPECT_NEAR(mo.times[i] - mo.times[i - 1], 1.0 / 30.0, 1e-12) << mo.name;
    }
  }
}

TEST(DefaultMotions, StartAndEndAtRestWithinLimits) {
  const Mannequin m = make_mannequin();
  const BodyModel& body = test::mannequin_body();  // the limits as the URDF states them
  for (const auto& mo : motions()) {
    EXPECT_EQ(mo.positions.front().norm(), 0.0) << mo.name;
    EXPECT_LT(mo.positions.back().norm(), 1e-12) << mo.name;
    EXPECT_LT((mo.root_poses.front().matrix() - m.rest_root.matrix()).norm(), 1e-12) << mo.name;
    EXPECT_LT((mo.root_poses.back().matrix() - m.rest_root.matrix()).norm(), 1e-9) << mo.name;
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(mo.positions[0].size(), 1e9), hi = -lo;
    for (const auto& q : mo.positions) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    int moving = 0;
    for (size_t j = 0; j < mo.joint_names.size(); ++j) {
      const BodyJoint& bj = body.joints()[static_cast<size_t>(body.joint_index(mo.joint_names[j]))];
      EXPECT_GE(lo[j], bj.lower) << mo.name << " " << bj.name;
      EXPECT_LE(hi[j], bj.upper) << mo.name << " " << bj.name;
      moving += hi[j] - lo[j] > 0.1 ? 1 : 0;
    }
    EXPECT_GE(moving, 4) << mo.name << ": hardly moves";
  }
}

TEST(DefaultMotions, SmoothWithinVelocityLimits) {
  const Mannequin m = make_mannequin();
  const double dt = 1.0 / 30.0;
  // Fastest link (origin) speed in the world, m/s: what the garments feel.
  double fastest_train = 0, fastest_held_out = 0;
  for (const auto& mo : motions()) {
    const size_t n = mo.times.size();
    double peak_speed = 0;
    auto previous = m.link_poses(mo.positions[0], mo.root_poses[0]);
    for (size_t i = 1; i < n; ++i) {
      const auto links = m.link_poses(mo.positions[i], mo.root_poses[i]);
      for (size_t l = 0; l < links.size(); ++l) {
        peak_speed =
            std::max(peak_speed, (links[l].translation() - previous[l].translation()).norm() / dt);
      }
      previous = links;
      const Eigen::VectorXd v = (mo.positions[i] - mo.positions[i - 1]) / dt;
      for (size_t j = 0; j < m.joints.size(); ++j) {
        EXPECT_LE(std::abs(v[j]), m.joints[j].velocity_limit) << mo.name << " " << m.joints[j].name;
      }
      const Isometry& a = mo.root_poses[i - 1];
      const Isometry& b = mo.root_poses[i];
      EXPECT_LT((b.translation() - a.translation()).norm() / dt, 1.5) << mo.name;
      EXPECT_LT(angle_between(a, b) / dt, 2.0) << mo.name;
    }
    (mo.held_out ? fastest_held_out : fastest_train) =
        std::max(mo.held_out ? fastest_held_out : fastest_train, peak_speed);
    // Bounded acceleration and jerk (second and third differences): C2 curves at 30 Hz.
    for (size_t i = 2; i < n; ++i) {
      const Eigen::VectorXd acc =
          (mo.positions[i] - 2 * mo.positions[i - 1] + mo.positions[i - 2]) / (dt * dt);
      EXPECT_LT(acc.cwiseAbs().maxCoeff(), 60.0) << mo.name << " at frame " << i;
      const Vec3 root_acc =
          (mo.root_poses[i].translation() - 2 * mo.root_poses[i - 1].translation() +
           mo.root_poses[i - 2].translation()) /
          (dt * dt);
      EXPECT_LT(root_acc.norm(), 15.0) << mo.name << " at frame " << i;
    }
    for (size_t i = 3; i < n; ++i) {
      const Eigen::VectorXd jerk = (mo.positions[i] - 3 * mo.positions[i - 1] +
                                    3 * mo.positions[i - 2] - mo.positions[i - 3]) /
                                   (dt * dt * dt);
      EXPECT_LT(jerk.cwiseAbs().maxCoeff(), 600.0) << mo.name << " at frame " << i;
    }
    // Eased start: the first frames barely move.
    EXPECT_LT((mo.positions[1] - mo.positions[0]).cwiseAbs().maxCoeff(), 1e-3) << mo.name;
  }
  // The held-out set holds a motion faster than anything trained on.
  EXPECT_GT(fastest_held_out, 1.2 * fastest_train);
}

TEST(DefaultMotions, FeetOnTheFloor) {
  const BodyModel& body = test::mannequin_body();
  const int left = body.link_index("left_foot"), right = body.link_index("right_foot");
  Points x;
  Eigen::VectorXd q(static_cast<Eigen::Index>(body.joints().size()));
  for (const auto& mo : motions()) {
    double highest_low = 0, deepest = 0;
    for (size_t i = 0; i < mo.times.size(); i += 3) {
      for (size_t j = 0; j < mo.joint_names.size(); ++j) {
        q[body.joint_index(mo.joint_names[j])] = mo.positions[i][static_cast<Eigen::Index>(j)];
      }
      body.pose(q, mo.root_poses[i], x);
      double low = 1e9;
      for (int v = 0; v < body.num_vertices(); ++v) {
        const int l = body.vertex_link()[static_cast<size_t>(v)];
        if (l == left || l == right) low = std::min(low, x(v, 2));
      }
      highest_low = std::max(highest_low, low);
      deepest = std::min(deepest, low);
    }
    // Standing: the lowest foot point stays at the floor; jumping: it leaves it.
    EXPECT_GT(deepest, -0.01) << mo.name << ": a foot sinks into the floor";
    if (mo.name == "jumping_jacks") {
      EXPECT_GT(highest_low, 0.03) << mo.name;
    } else {
      EXPECT_LT(highest_low, 0.01) << mo.name << ": both feet leave the floor";
    }
  }
}

TEST(GripperMotion, SmoothStartsAtRestNeverStretchesTheTowel) {
  const FrameMotion g = make_gripper_motion();
  EXPECT_NO_THROW(g.validate());
  EXPECT_EQ(g.rate_hz, 30.0);
  ASSERT_EQ(g.frame_names, (std::vector<std::string>{kGripperLeft, kGripperRight}));
  const double duration = g.times.back();
  EXPECT_GE(duration, 5.0);
  EXPECT_LE(duration, 20.0);
  const auto rest = gripper_rest_poses();
  const double rest_gap = (rest[0].second.translation() - rest[1].second.translation()).norm();
  const double dt = 1.0 / 30.0;
  double max_speed = 0, max_rise = 0;
  for (size_t f = 0; f < 2; ++f) {
    const auto& p = g.poses[f];
    EXPECT_LT((p.front().matrix() - rest[f].second.matrix()).norm(), 1e-12);
    EXPECT_LT((p.back().matrix() - rest[f].second.matrix()).norm(), 1e-9);
    for (size_t i = 1; i < p.size(); ++i) {
      max_speed = std::max(max_speed, (p[i].translation() - p[i - 1].translation()).norm() / dt);
      EXPECT_LT(angle_between(p[i - 1], p[i]) / dt, 2.0);
      max_rise = std::max(max_rise, p[i].translation().z() - rest[f].second.translation().z());
    }
    for (size_t i = 2; i < p.size(); ++i) {
      const Vec3 acc =
          (p[i].translation() - 2 * p[i - 1].translation() + p[i - 2].translation()) / (dt * dt);
      EXPECT_LT(acc.norm(), 15.0);
    }
  }
  EXPECT_GT(max_speed, 0.3);  // it does wave and shake
  EXPECT_GT(max_rise, 0.05);
  for (size_t i = 0; i < g.times.size(); ++i) {
    const double gap = (g.poses[0][i].translation() - g.poses[1][i].translation()).norm();
    EXPECT_LE(gap, rest_gap + 1e-9) << "frame " << i;
  }
}

// Every file of a folder, by relative path.
std::map<std::string, std::string> read_tree(const std::filesystem::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    files[std::filesystem::relative(e.path(), root).string()] =
        std::string(std::istreambuf_iterator<char>(in), {});
  }
  return files;
}

TEST(DefaultScene, GeneratorIsDeterministic) {
  test::TempDir a, b;
  write_default_scene(a.path().string());
  write_default_scene(b.path().string());
  const auto files_a = read_tree(a.path()), files_b = read_tree(b.path());
  EXPECT_EQ(files_a.size(), 1u + 17u + 2u * 4u);  // URDF, link meshes, garment OBJ + YAML
  EXPECT_TRUE(files_a.count("mannequin/mannequin.urdf"));
  EXPECT_TRUE(files_a.count("garments/skirt.yaml"));
  EXPECT_TRUE(files_a == files_b);
  // The data in code as well.
  const auto m1 = make_default_motions(), m2 = make_default_motions();
  ASSERT_EQ(m1.size(), m2.size());
  for (size_t i = 0; i < m1.size(); ++i) {
    ASSERT_EQ(m1[i].positions.size(), m2[i].positions.size());
    for (size_t f = 0; f < m1[i].positions.size(); ++f) {
      ASSERT_EQ(m1[i].positions[f], m2[i].positions[f]);
      ASSERT_EQ(m1[i].root_poses[f].matrix(), m2[i].root_poses[f].matrix());
    }
  }
  const FrameMotion g1 = make_gripper_motion(), g2 = make_gripper_motion();
  for (size_t f = 0; f < g1.poses.size(); ++f) {
    for (size_t i = 0; i < g1.times.size(); ++i)
      ASSERT_EQ(g1.poses[f][i].matrix(), g2.poses[f][i].matrix());
  }
}

}  // namespace
}  // namespace hood_cloth::assets
