// Retargeting: answers known by hand on a two-bone arm (elbow angle, T-pose alignment, best fit
// of a rotation the joint cannot follow, root translation, 120 -> 30 Hz), the filter's
// response, the lead-in, map and URDF errors, and the CMU clips on the mannequin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "hood_cloth/mocap/clearance.h"
#include "hood_cloth/mocap/posed_body.h"
#include "mocap_test_util.h"

namespace hood_cloth {
namespace {

constexpr double kPi = 3.14159265358979323846;
using mocap_test::arm_bvh;
using mocap_test::arm_map;
using mocap_test::arm_urdf;

// One frame of the arm: root position (cm) and the elbow's X and Y rotations (degrees).
std::vector<double> arm_frame(double elbow_x, double elbow_y = 0, const Vec3& root = Vec3::Zero(),
                              double elbow_z = 0) {
  return {root.x(), root.y(), root.z(), 0, 0, 0, 0, 0, 0, elbow_z, elbow_x, elbow_y};
}

struct Arm {
  BvhClip clip;
  KinematicTree tree = KinematicTree::from_urdf_string(arm_urdf(), "arm.urdf");
  RetargetMap map;
  Arm(const std::vector<std::vector<double>>& frames, bool t_pose = false,
      const std::string& extra = "")
      : clip(parse_bvh(arm_bvh(frames, t_pose), "arm.bvh")),
        map(RetargetMap::from_yaml_string(arm_map(extra), "arm.yaml")) {}
  // Retargeted at the capture rate, no lead-in: output frame i is capture frame i.
  JointMotion motion() const {
    RetargetOptions o;
    o.rate_hz = clip.rate_hz();
    o.lead_in = 0;
    return Retargeter(clip, tree, map).retarget(clip, o);
  }
  double q(const JointMotion& m, int frame, const std::string& joint) const {
    return m.positions[static_cast<size_t>(frame)][tree.joint_index(joint)];
  }
};

TEST(Retarget, ElbowBent90DegreesComesOutAs90Degrees) {
  // Rotating the BVH elbow by -90 degrees about X (the skeleton's left) swings the forearm
  // forward: the URDF elbow (axis -y, positive forward) reads +90 degrees.
  const Arm arm({arm_frame(0), arm_frame(-90), arm_frame(-45)});
  const JointMotion m = arm.motion();
  ASSERT_EQ(m.num_frames(), 3);
  EXPECT_NEAR(arm.q(m, 0, "elbow"), 0.0, 1e-9);
  EXPECT_NEAR(arm.q(m, 1, "elbow"), kPi / 2, 1e-6);
  EXPECT_NEAR(arm.q(m, 2, "elbow"), kPi / 4, 1e-6);
  for (const char* j : {"shoulder_x", "shoulder_y", "shoulder_z"}) {
    EXPECT_NEAR(arm.q(m, 1, j), 0.0, 1e-6) << j;
  }
  // The forearm's tip, from the URDF's forward kinematics, points forward (+x) from the elbow.
  std::vector<Isometry> poses;
  arm.tree.link_poses(m.positions[1], m.root_poses[1], poses);
  const Vec3 tip = poses[static_cast<size_t>(arm.tree.link_index("forearm"))] * Vec3(0, 0, -0.25);
  const Vec3 elbow = poses[static_cast<size_t>(arm.tree.link_index("forearm"))].translation();
  EXPECT_TRUE((tip - elbow).isApprox(Vec3(0.25, 0, 0), 1e-6)) << (tip - elbow).transpose();
  EXPECT_EQ(m.joint_names, arm.tree.joint_names());
}

TEST(Retarget, TPoseSkeletonIsAlignedToTheHangingArm) {
  // The BVH arm points to the skeleton's left at rest; the URDF arm hangs down. Rest maps to
  // the URDF's rest pose up to the shoulder's abduction: the BVH arm lowered by 90 degrees (Z
  // rotation -90 at the shoulder) is q = 0, and an elbow bent forward (about -Y, the bone's
  // rest up axis) by 90 degrees on the lowered arm is the URDF elbow at +90 degrees.
  std::vector<double> lowered(12, 0.0), bent(12, 0.0);
  lowered[6] = -90;  // Shoulder Zrotation
  bent[6] = -90;
  bent[11] = -90;  // Elbow Yrotation (about the vertical axis in the T-pose frame)
  const Arm arm({lowered, bent}, true);
  const JointMotion m = arm.motion();
  for (const char* j : {"shoulder_x", "shoulder_y", "shoulder_z", "elbow"}) {
    EXPECT_NEAR(arm.q(m, 0, j), 0.0, 1e-6) << j;
  }
  EXPECT_NEAR(arm.q(m, 1, "elbow"), kPi / 2, 1e-6);
  EXPECT_NEAR(arm.q(m, 1, "shoulder_x"), 0.0, 1e-6);
}

TEST(Retarget, FewerDegreesOfFreedomTakeTheBestFit) {
  // The BVH elbow also twists the forearm 30 degrees about its own axis, which the 1-axis URDF
  // elbow cannot do: the least-squares fit keeps the 90 degree bend and leaves a 30 degree
  // misfit.
  const Arm arm({arm_frame(-90, 30)});
  const Retargeter r(arm.clip, arm.tree, arm.map);
  Eigen::VectorXd q;
  Isometry root;
  std::vector<double> misfit, direction;
  r.solve_frame(arm.clip, 0, q, root, &misfit, &direction);
  EXPECT_NEAR(q[arm.tree.joint_index("elbow")], kPi / 2, 1e-6);
  ASSERT_EQ(misfit.size(), 3u);
  EXPECT_NEAR(misfit[2], 30 * kPi / 180, 1e-6);
  EXPECT_NEAR(direction[2], 0.0, 1e-6);  // the forearm still points the captured way
  // Past the limit (elbow 0..2.6 rad): bending backwards clamps at 0.
  const Arm back({arm_frame(60)});
  r.solve_frame(back.clip, 0, q, root, &misfit);
  EXPECT_NEAR(q[arm.tree.joint_index("elbow")], 0.0, 1e-12);
  EXPECT_NEAR(misfit[2], 60 * kPi / 180, 1e-6);
}

TEST(Retarget, RootTranslationInMetresAndZUp) {
  // BVH root at X = 100 cm (left), Y = 90 cm (up), Z = 50 cm (forward) is (0.5, 1.0, 0.9) m in
  // REP-103; a root turned 90 degrees about Y (the BVH up axis) turns to the left about z.
  std::vector<double> turned = arm_frame(0, 0, Vec3(100, 90, 50));
  turned[5] = 90;  // Hips Yrotation
  const Arm arm({arm_frame(0, 0, Vec3(100, 90, 50)), turned});
  const JointMotion m = arm.motion();
  EXPECT_TRUE(m.root_poses[0].translation().isApprox(Vec3(0.5, 1.0, 0.9), 1e-12));
  EXPECT_TRUE(m.root_poses[0].linear().isApprox(Mat3::Identity(), 1e-9));
  const Mat3 left = Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(m.root_poses[1].linear().isApprox(left, 1e-9));
  // align_start moves the first root above the origin facing +x; heights are kept.
  Arm aligned({turned, turned});
  std::string map = arm_map();
  map.replace(map.find("align_start: false"), 18, "align_start: true");
  aligned.map = RetargetMap::from_yaml_string(map, "aligned.yaml");
  const JointMotion a = aligned.motion();
  EXPECT_TRUE(a.root_poses[0].translation().isApprox(Vec3(0, 0, 0.9), 1e-9));
  EXPECT_TRUE(a.root_poses[0].linear().isApprox(Mat3::Identity(), 1e-9));
}

TEST(Retarget, FrameRateConversion120To30) {
  // 1 s at 120 Hz (121 frames) of an elbow swinging at 1 Hz around 45 degrees.
  std::vector<std::vector<double>> frames;
  for (int i = 0; i <= 120; ++i) {
    const double t = i / 120.0;
    frames.push_back(arm_frame(-(45 + 30 * std::sin(2 * kPi * t))));
  }
  Arm arm(frames);
  RetargetOptions o;  // 30 Hz
  o.lead_in = 0.5;
  RetargetStats stats;
  const JointMotion m = Retargeter(arm.clip, arm.tree, arm.map).retarget(arm.clip, o, &stats);
  EXPECT_EQ(stats.lead_in_frames, 15);
  ASSERT_EQ(m.num_frames(), 15 + 31);
  EXPECT_DOUBLE_EQ(m.rate_hz, 30.0);
  EXPECT_DOUBLE_EQ(m.start_stamp, 1.0);
  for (int k = 0; k < m.num_frames(); ++k)
    EXPECT_NEAR(m.times[static_cast<size_t>(k)], k / 30.0, 1e-12);
  for (int k = 0; k <= 30; ++k) {
    const double t = k / 30.0;
    EXPECT_NEAR(arm.q(m, 15 + k, "elbow"), (45 + 30 * std::sin(2 * kPi * t)) * kPi / 180,
                0.3 * kPi / 180)
        << "t = " << t;
  }
  // The lead-in eases from the rest pose (q = 0, root at the map's rest_root) to frame 0.
  EXPECT_NEAR(arm.q(m, 0, "elbow"), 0.0, 1e-12);
  EXPECT_TRUE(m.root_poses[0].isApprox(Isometry::Identity(), 1e-12));
  EXPECT_NEAR(arm.q(m, 1, "elbow"), 0.0, 0.01);  // smootherstep: flat at the start
  for (int k = 1; k < 15; ++k) EXPECT_GE(arm.q(m, k, "elbow"), arm.q(m, k - 1, "elbow"));
  // Start and duration select a window.
  o.start = 0.5;
  o.duration = 0.2;
  o.lead_in = 0;
  const JointMotion w = Retargeter(arm.clip, arm.tree, arm.map).retarget(arm.clip, o);
  ASSERT_EQ(w.num_frames(), 7);
  EXPECT_NEAR(arm.q(w, 0, "elbow"), 45 * kPi / 180, 0.3 * kPi / 180);  // sin(pi) = 0
}

TEST(Retarget, LanczosPassesHumanMotionAndStopsAliasing) {
  // 2 s at 120 Hz: a 2 Hz sine passes to 1%; a 25 Hz one (above the 15 Hz Nyquist rate of
  // 30 Hz, where plain decimation would alias it to 5 Hz at full amplitude) is removed.
  std::vector<Eigen::VectorXd> samples;
  for (int i = 0; i <= 240; ++i) {
    const double t = i / 120.0;
    Eigen::VectorXd v(2);
    v << std::sin(2 * kPi * 2 * t), std::cos(2 * kPi * 25 * t);
    samples.push_back(v);
  }
  std::vector<double> times;
  for (int k = 0; k <= 60; ++k) times.push_back(k / 30.0);
  const auto out = lanczos_resample(samples, 120, 30, times);
  ASSERT_EQ(out.size(), times.size());
  double alias = 0, naive = 0;
  for (size_t k = 3; k + 3 < out.size(); ++k) {  // away from the ends
    EXPECT_NEAR(out[k][0], std::sin(2 * kPi * 2 * times[k]), 0.01) << times[k];
    alias = std::max(alias, std::abs(out[k][1]));
    naive = std::max(naive, std::abs(samples[4 * k][1]));
  }
  EXPECT_LT(alias, 0.05);
  EXPECT_GT(naive, 0.9);
  // At the input rate it interpolates through the samples.
  const auto same = lanczos_resample(samples, 120, 120, {0.5, 1.0});
  EXPECT_NEAR(same[0][1], samples[60][1], 1e-12);
  EXPECT_THROW(lanczos_resample({}, 120, 30, times), Error);
  EXPECT_THROW(lanczos_resample(samples, 0, 30, times), Error);
}

TEST(Retarget, BadOptionsAndOtherSkeletons) {
  const Arm arm({arm_frame(0), arm_frame(10)});
  const Retargeter r(arm.clip, arm.tree, arm.map);
  RetargetOptions o;
  o.rate_hz = 0;
  EXPECT_THROW(r.retarget(arm.clip, o), RetargetError);
  o = RetargetOptions{};
  o.start = 5;
  EXPECT_THROW(r.retarget(arm.clip, o), RetargetError);
  o = RetargetOptions{};
  o.lead_in = -1;
  EXPECT_THROW(r.retarget(arm.clip, o), RetargetError);
  BvhClip other = arm.clip;
  other.joints[1].name = "LeftShoulder";
  EXPECT_THROW(r.retarget(other, RetargetOptions{}), RetargetError);
}

// The message of the RetargetError that making a retargeter with `map` throws, or "".
std::string map_error(const std::string& map, bool t_pose = false) {
  try {
    const Arm arm({arm_frame(0), arm_frame(-30)}, t_pose);
    const RetargetMap m = RetargetMap::from_yaml_string(map, "bad.yaml");
    Retargeter(arm.clip, arm.tree, m);
  } catch (const RetargetError& e) {
    return e.what();
  }
  return "";
}

TEST(Retarget, MapErrorsNameFileLineAndName) {
  EXPECT_EQ(map_error(arm_map()), "");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {arm_map("extra_key: 1\n"), "bad.yaml:8: the retargeting map: unknown key 'extra_key'"},
      {"bvh: {units: 0.01, axes: {forward: z, left: x, up: q}}\n",
       "bad.yaml:1: bvh axes: up: 'q' is not one of x, y, z"},
      {"bvh: {units: 0.01, axes: {forward: z, left: -x, up: y}}\n",
       "bad.yaml:1: bvh axes: forward, left, up form a left-handed frame"},
      {"bvh: {units: 0.01, axes: {forward: z, left: z, up: y}}\n",
       "bad.yaml:1: bvh axes: forward, left and up must be three different axes"},
      {"bvh: {axes: {forward: z, left: x, up: y}}\nroot: {link: base, bvh: Hips}\n",
       "bad.yaml:2: root (link 'base'): missing 'bvh_tip'"},
      {"bvh: {units: [1], axes: {forward: z, left: x, up: y}}\n",
       "bad.yaml:1: bvh units must be a number"},
      {"bvh: {axes: {forward: z, left: x, up: y}}\nroot: {link: [\n", "bad.yaml:"},
      // Names that the skeleton or the body lack.
      {"bvh: {units: 0.01, axes: {forward: z, left: x, up: y}}\n"
       "root: {link: base, bvh: Hips, bvh_tip: Shoulder, link_tip: shoulder_x_link}\n"
       "bones:\n"
       "  - {link: forearm, bvh: Wrist, bvh_tip: Elbow_End, link_direction: [0, 0, -1]}\n",
       "bad.yaml:4: BVH joint 'Wrist' is not in arm.bvh"},
      {"bvh: {axes: {forward: z, left: x, up: y}}\n"
       "root: {link: hand, bvh: Hips, bvh_tip: Shoulder, link_tip: upper_arm}\n",
       "bad.yaml:2: URDF link 'hand' is not in body 'arm'"},
      {"bvh: {axes: {forward: z, left: x, up: y}}\n"
       "root: {link: upper_arm, bvh: Hips, bvh_tip: Shoulder, link_tip: forearm}\n",
       "bad.yaml:2: the root maps to link 'upper_arm', but the root link of body 'arm' is 'base'"},
      {"bvh: {axes: {forward: z, left: x, up: y}}\n"
       "root: {link: base, bvh: Hips, bvh_tip: Hips, link_tip: upper_arm}\n",
       "bad.yaml:2: BVH joint 'Hips' and its tip 'Hips' coincide in the rest pose"},
      {arm_map("limits: {knee: [0, 1]}\n"),
       "bad.yaml: limits: joint 'knee' is not a movable joint"},
      {arm_map("limits: {elbow: [3, 4]}\n"),
       "bad.yaml: limits: joint 'elbow': [3, 4] does not overlap the URDF range"},
  };
  for (const auto& [map, expected] : cases) {
    const std::string message = map_error(map);
    EXPECT_EQ(message.rfind(expected, 0), 0u)
        << "expected a message starting with\n  " << expected << "\ngot\n  " << message;
  }
  EXPECT_NE(
      map_error("bvh: {axes: {forward: z, left: x, up: y}}\nroot: {link: [\n").find("YAML error"),
      std::string::npos);
  EXPECT_THROW(RetargetMap::from_yaml_file("/nonexistent/map.yaml"), RetargetError);
}

TEST(Retarget, HingeAxisIsEstimatedFromTheClip) {
  // A skeleton whose elbow bends about an axis yawed 30 degrees (about the hanging bone, Y)
  // from the URDF's: its rest arm is twisted. With `hinge` the URDF elbow reads the bend in
  // full; without it, only the bend's component about its own axis (53 of 60 degrees).
  std::vector<std::vector<double>> frames;
  for (int i = 0; i <= 20; ++i) frames.push_back(arm_frame(-3.0 * i));
  // The elbow rotation Ry(30) Rx(a) Ry(-30) as Z X Y channels.
  for (auto& f : frames) {
    const double a = f[10] * kPi / 180;
    const Mat3 r =
        (Eigen::AngleAxisd(30 * kPi / 180, Vec3::UnitY()) * Eigen::AngleAxisd(a, Vec3::UnitX()) *
         Eigen::AngleAxisd(-30 * kPi / 180, Vec3::UnitY()))
            .toRotationMatrix();
    const Vec3 zxy = r.eulerAngles(2, 0, 1);
    f[9] = zxy[0] * 180 / kPi;
    f[10] = zxy[1] * 180 / kPi;
    f[11] = zxy[2] * 180 / kPi;
  }
  const std::string hinge_map =
      "bvh: {units: 0.01, axes: {forward: z, left: x, up: y}}\n"
      "root: {link: base, bvh: Hips, bvh_tip: Shoulder, link_tip: shoulder_x_link}\n"
      "bones:\n"
      "  - {link: upper_arm, bvh: Shoulder, bvh_tip: Elbow, link_tip: forearm, hinge: Elbow}\n"
      "  - {link: forearm, bvh: Elbow, bvh_tip: Elbow_End, link_direction: [0, 0, -1],"
      " hinge: Elbow}\n"
      "floor: 0\nalign_start: false\n";
  Arm arm(frames);
  arm.map = RetargetMap::from_yaml_string(hinge_map, "hinge.yaml");
  const JointMotion with = arm.motion();
  EXPECT_NEAR(arm.q(with, 20, "elbow"), 60 * kPi / 180, 1e-6);
  const Arm plain(frames);
  const JointMotion without = plain.motion();
  EXPECT_NEAR(plain.q(without, 20, "elbow"), 2 * std::atan(std::tan(kPi / 6) * std::cos(kPi / 6)),
              1e-6);
  // A hinge that never rotates has no axis.
  Arm still({arm_frame(0), arm_frame(0)});
  EXPECT_THROW(
      Retargeter(still.clip, still.tree, RetargetMap::from_yaml_string(hinge_map, "h.yaml")),
      RetargetError);
}

TEST(KinematicTree, MatchesBodyModelOrderAndKinematics) {
  const BodyModel& body = mocap_test::mannequin_body();
  const KinematicTree& tree = mocap_test::mannequin_tree();
  ASSERT_EQ(tree.joints().size(), body.joints().size());
  for (size_t j = 0; j < tree.joints().size(); ++j) {
    EXPECT_EQ(tree.joints()[j].name, body.joints()[j].name);
    EXPECT_EQ(tree.joints()[j].lower, body.joints()[j].lower);
    EXPECT_EQ(tree.joints()[j].upper, body.joints()[j].upper);
  }
  ASSERT_EQ(tree.links().size(), body.link_names().size());
  Eigen::VectorXd q =
      Eigen::VectorXd::LinSpaced(static_cast<Eigen::Index>(tree.joints().size()), -0.4, 0.6);
  Isometry root = Isometry::Identity();
  root.translate(Vec3(0.3, -0.2, 0.9));
  root.rotate(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  std::vector<Isometry> a;
  tree.link_poses(q, root, a);
  const std::vector<Isometry> b = body.link_poses(q, root);
  for (size_t l = 0; l < a.size(); ++l) {
    EXPECT_EQ(tree.links()[l].name, body.link_names()[l]);
    EXPECT_TRUE(a[l].isApprox(b[l], 1e-12)) << tree.links()[l].name;
  }
  EXPECT_THROW(tree.link_poses(Eigen::VectorXd::Zero(2), root, a), Error);
  EXPECT_THROW(KinematicTree::from_urdf_string("<robot name='x'><link></robot>", "bad.urdf"),
               UrdfError);
  EXPECT_THROW(KinematicTree::from_urdf_file("/nonexistent.urdf"), UrdfError);
}

// KinematicTree and BodyModel read joints with the same read_urdf_joint(): they refuse the same
// joints with the same message.
TEST(KinematicTree, RefusesTheJointsBodyModelRefusesWithTheSameMessage) {
  const std::string links = R"(<link name="a"/><link name="b"/>)";
  const std::vector<std::string> joints = {
      R"(<joint name="free" type="floating"><parent link="a"/><child link="b"/></joint>)",
      R"(<joint name="flat" type="planar"><parent link="a"/><child link="b"/></joint>)",
      R"(<joint name="spin" type="continuous"><parent link="a"/><child link="b"/>
           <axis xyz="0 0 0"/></joint>)"};
  for (const std::string& joint : joints) {
    const std::string xml = "<robot name='r'>" + links + joint + "</robot>";
    std::string tree_message, body_message;
    try {
      KinematicTree::from_urdf_string(xml, "joint.urdf");
    } catch (const UrdfError& e) {
      tree_message = e.what();
    }
    try {
      BodyModel::from_urdf_string(xml, "", "joint.urdf");
    } catch (const UrdfError& e) {
      body_message = e.what();
    }
    EXPECT_NE(tree_message.find("joint.urdf: joint '"), std::string::npos) << tree_message;
    EXPECT_EQ(tree_message, body_message);
  }
}

// The real clips on the mannequin with the bundled map.
struct ClipRun {
  JointMotion motion;
  RetargetStats stats;
};
const ClipRun& cmu_run(const std::string& file) {
  static std::map<std::string, ClipRun> runs;
  auto it = runs.find(file);
  if (it == runs.end()) {
    const BvhClip clip = read_bvh(mocap_test::source_file("data/mocap/" + file));
    const RetargetMap map =
        RetargetMap::from_yaml_file(mocap_test::source_file("config/retarget/mannequin_cmu.yaml"));
    ClipRun run;
    run.motion = Retargeter(clip, mocap_test::mannequin_tree(), map)
                     .retarget(clip, RetargetOptions{}, &run.stats);
    it = runs.emplace(file, std::move(run)).first;
  }
  return it->second;
}

class CmuClip : public ::testing::TestWithParam<std::pair<std::string, int>> {};

TEST_P(CmuClip, StaysWithinLimitsWithFeetNearTheFloor) {
  const auto& [file, capture_frames] = GetParam();
  const ClipRun& run = cmu_run(file);
  const JointMotion& m = run.motion;
  const BodyModel& body = mocap_test::mannequin_body();
  // 30 Hz over the whole clip after a 1 s lead-in that starts at the rest pose.
  const int expected =
      30 + static_cast<int>(std::floor((capture_frames - 1) / 120.0 * 30 + 1e-9)) + 1;
  EXPECT_EQ(m.num_frames(), expected);
  EXPECT_EQ(run.stats.lead_in_frames, 30);
  EXPECT_EQ(m.joint_names, mocap_test::mannequin_tree().joint_names());
  EXPECT_TRUE(m.positions[0].isZero(0));
  EXPECT_TRUE(m.root_poses[0].translation().isApprox(Vec3(0, 0, 0.95), 1e-12));
  EXPECT_TRUE(run.stats.unmapped_joints.empty());
  // Joint limits, every frame.
  for (int f = 0; f < m.num_frames(); ++f) {
    for (size_t j = 0; j < body.joints().size(); ++j) {
      const double v = m.positions[static_cast<size_t>(f)][static_cast<Eigen::Index>(j)];
      ASSERT_GE(v, body.joints()[j].lower) << body.joints()[j].name << " frame " << f;
      ASSERT_LE(v, body.joints()[j].upper) << body.joints()[j].name << " frame " << f;
    }
  }
  // Feet: the lowest vertex of the foot meshes, per frame after the lead-in.
  const int lf = body.link_index("left_foot"), rf = body.link_index("right_foot");
  std::vector<double> lowest;
  Points x;
  for (int f = run.stats.lead_in_frames; f < m.num_frames(); ++f) {
    body.pose(body_positions(body, m, f), m.root_poses[static_cast<size_t>(f)], x);
    double low = std::numeric_limits<double>::infinity();
    for (int v = 0; v < x.rows(); ++v) {
      const int link = body.vertex_link()[static_cast<size_t>(v)];
      if (link == lf || link == rf) low = std::min(low, x(v, 2));
    }
    lowest.push_back(low);
  }
  std::sort(lowest.begin(), lowest.end());
  const double median = lowest[lowest.size() / 2];
  RecordProperty("foot_lowest_min_mm", static_cast<int>(std::lround(1000 * lowest.front())));
  RecordProperty("foot_lowest_max_mm", static_cast<int>(std::lround(1000 * lowest.back())));
  // Measured: median within 1 mm of the floor, 90% within 4 cm, the extremes -5.8 / +2.3 cm.
  EXPECT_NEAR(median, 0.0, 0.01) << file;
  const auto near_floor =
      std::count_if(lowest.begin(), lowest.end(), [](double z) { return std::abs(z) <= 0.04; });
  EXPECT_GE(near_floor, 0.9 * static_cast<double>(lowest.size())) << file;
  EXPECT_GT(lowest.front(), -0.08) << file;
  EXPECT_LT(lowest.back(), 0.05) << file;
  // It walks: the pelvis travels more than a metre and a half.
  const Vec3 travel = m.root_poses.back().translation() - m.root_poses[30].translation();
  EXPECT_GT(travel.head<2>().norm(), 1.5) << file;
  // The fitted rotations follow the capture where the mannequin has the joints for it.
  for (size_t b = 0; b < run.stats.bone_links.size(); ++b) {
    const std::string& link = run.stats.bone_links[b];
    const double limit = link.find("foot") != std::string::npos   ? 20
                         : link.find("hand") != std::string::npos ? 30
                                                                  : 5;
    EXPECT_LT(run.stats.bone_mean_misfit[b] * 180 / kPi, limit) << file << " " << link;
  }
}

INSTANTIATE_TEST_SUITE_P(Clips, CmuClip,
                         ::testing::Values(std::pair<std::string, int>{"cmu_131_01_walk.bvh", 995},
                                           std::pair<std::string, int>{"cmu_131_02_walk.bvh",
                                                                       1248}));

// The bundled map's clearance rules on the real training clip, as hood_bvh_to_bag applies them:
// the forearms and hands end 1 cm outside the pelvis, abdomen and thighs, the upper arms 1.5 cm
// outside the chest and abdomen below 10 cm from the shoulder, where the tube top's hem is
// pinned 1 cm off the chest (each was up to 8 mm inside). Every third frame (10 Hz), to keep the
// test short under the sanitizers; the contact left as captured: the kneel rests the right
// forearm on the raised right thigh.
TEST(CmuClearance, RulesKeepTheArmsOutOfTheTorso) {
  const JointMotion& full = cmu_run("cmu_131_01_walk.bvh").motion;
  JointMotion motion = full;
  motion.times.clear();
  motion.positions.clear();
  motion.root_poses.clear();
  for (size_t f = 0; f < full.times.size(); f += 3) {
    motion.times.push_back(full.times[f]);
    motion.positions.push_back(full.positions[f]);
    motion.root_poses.push_back(full.root_poses[f]);
  }
  motion.rate_hz = full.rate_hz / 3;
  const RetargetMap map =
      RetargetMap::from_yaml_file(mocap_test::source_file("config/retarget/mannequin_cmu.yaml"));
  ASSERT_EQ(map.clearance.rules.size(), 5u);
  const BodyModel& body = mocap_test::mannequin_body();
  const std::vector<ClearanceStats> stats = keep_links_clear(body, map.clearance, motion);
  ASSERT_EQ(stats.size(), 5u);
  for (size_t r = 0; r < stats.size(); ++r) {
    const ClearanceRule& rule = map.clearance.rules[r];
    const double margin = std::isnan(rule.margin) ? map.clearance.margin : rule.margin;
    EXPECT_LT(stats[r].min_clearance_before, margin) << "rule " << r;
    EXPECT_LT(stats[r].max_correction, map.clearance.max_angle + 1e-9) << "rule " << r;
    if (rule.joint == "right_shoulder_abduction" && rule.links[0] == "right_forearm") {
      // The kneel's contact (54 mm deep here): no turn within max_angle separates it; the last
      // rule, at the hip, does.
      EXPECT_GE(stats[r].min_clearance_after, stats[r].min_clearance_before);
      continue;
    }
    EXPECT_GT(stats[r].frames_corrected, 0) << "rule " << r;
    EXPECT_GE(stats[r].min_clearance_after, margin - 1e-3) << "rule " << r;
  }
  EXPECT_EQ(map.clearance.rules.back().joint, "right_hip_flexion");
  // After the hip rule the right forearm and hand are outside the right thigh in every frame
  // (the kneel had them 54 mm inside it here, 57 mm at 30 Hz).
  double least = 1.0;
  for (int f = 0; f < motion.num_frames(); ++f) {
    least = std::min(least, link_clearance(body, {"right_forearm", "right_hand"}, {"right_thigh"},
                                           body_positions(body, motion, f),
                                           motion.root_poses[static_cast<size_t>(f)]));
  }
  EXPECT_GT(least, 0.0);
}

TEST(PosedBody, PosesByJointNameAtFramesAndTimes) {
  const BodyModel& body = mocap_test::mannequin_body();
  const ClipRun& run = cmu_run("cmu_131_01_walk.bvh");
  // Frame 0 is the rest pose.
  const TriMesh rest = posed_body(body, run.motion, 0);
  Points expected;
  Isometry rest_root = Isometry::Identity();
  rest_root.translation() = Vec3(0, 0, 0.95);
  body.pose(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size())), rest_root,
            expected);
  EXPECT_TRUE(rest.vertices.isApprox(expected, 1e-12));
  EXPECT_EQ(rest.faces, body.faces());
  // Joint order of the motion does not matter: shuffle it.
  JointMotion shuffled = run.motion;
  std::reverse(shuffled.joint_names.begin(), shuffled.joint_names.end());
  for (auto& p : shuffled.positions) p.reverseInPlace();
  const TriMesh a = posed_body(body, run.motion, 100);
  EXPECT_TRUE(posed_body(body, shuffled, 100).vertices.isApprox(a.vertices, 1e-12));
  EXPECT_TRUE(
      posed_body_at(body, run.motion, run.motion.times[100]).vertices.isApprox(a.vertices, 1e-9));
  EXPECT_THROW(posed_body(body, run.motion, run.motion.num_frames()), Error);
  EXPECT_THROW(posed_body_at(body, run.motion, std::nan("")), Error);
}

}  // namespace
}  // namespace hood_cloth
