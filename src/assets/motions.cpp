// The default body motions and the towel's gripper motion: sums of sines and raised cosines
// about the rest pose, faded in and out by a C2 envelope, feet kept on the floor by a smooth
// minimum over sole points.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <utility>

#include "hood_cloth/assets/default_scene.h"

namespace hood_cloth::assets {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 30.0;  // Hz

// Quintic smoothstep on [0, 1]: zero first and second derivatives at both ends (C2).
double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (x * (6 * x - 15) + 10);
}

// 1 on [a + ramp, b - ramp], 0 outside [a, b], C2 in between.
double window(double t, double a, double b, double ramp) {
  return smoothstep((t - a) / ramp) * smoothstep((b - t) / ramp);
}

// sin^2(pi f t + phase): a raised cosine in [0, 1], smooth, period 1/f.
double raised(double t, double f, double phase = 0) {
  const double s = std::sin(kPi * f * t + phase);
  return s * s;
}

// Joint angles by name, for writing motions readably.
class Pose {
 public:
  explicit Pose(const Mannequin& m)
      : m_(m), q_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m.joints.size()))) {}
  double& operator[](const std::string& joint) {
    const int i = m_.joint_index(joint);
    if (i < 0) throw Error(fmt::format("default motions: no joint '{}'", joint));
    return q_[i];
  }
  // Both sides at once: "shoulder_abduction" sets left_ and right_.
  void both(const std::string& joint, double value) {
    (*this)["left_" + joint] = value;
    (*this)["right_" + joint] = value;
  }
  Eigen::VectorXd& q() { return q_; }

 private:
  const Mannequin& m_;
  Eigen::VectorXd q_;
};

// A motion as offsets from the rest pose: fills `pose` (already zero) and `root` (pelvis motion
// relative to its rest pose, already identity) at time t for envelope value e in [0, 1].
using MotionFn = std::function<void(double t, double e, Pose& pose, Isometry& root)>;

struct MotionDef {
  std::string name;
  bool held_out = false;
  double duration = 0;   // s
  double ease = 1.0;     // s of fade in and fade out
  bool grounded = true;  // shift the pelvis vertically so the feet rest on the floor
  double hop = 0;        // m, extra height of the jump signal below
  std::function<double(double)> hop_shape;  // in [0, 1]
  MotionFn fn;
};

// Sole points of each foot in its frame (heel and ball, on the floor at rest).
const Vec3 kSolePoints[] = {{-0.025, 0, -0.07}, {0.15, 0, -0.07}};

// Smooth minimum (log-sum-exp, 4 mm) of the sole heights: keeps the root height smooth while
// the supporting foot changes.
double sole_height(const Mannequin& m, const Eigen::VectorXd& q, const Isometry& root) {
  constexpr double kTau = 0.004;
  const auto poses = m.link_poses(q, root);
  double sum = 0;
  for (const char* foot : {"left_foot", "right_foot"}) {
    const Isometry& p = poses[static_cast<size_t>(m.link_index(foot))];
    for (const Vec3& s : kSolePoints) sum += std::exp(-(p * s).z() / kTau);
  }
  return -kTau * std::log(sum);
}

Isometry rpy_translation(double roll, double pitch, double yaw, const Vec3& xyz) {
  Isometry t = Isometry::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                Eigen::AngleAxisd(roll, Vec3::UnitX()))
                   .toRotationMatrix();
  t.translation() = xyz;
  return t;
}

JointMotion generate(const Mannequin& m, const MotionDef& def) {
  JointMotion out;
  out.name = def.name;
  out.held_out = def.held_out;
  out.rate_hz = kRate;
  out.joint_names = m.joint_names();
  const int frames = static_cast<int>(std::lround(def.duration * kRate)) + 1;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m.joints.size()));
  const double rest_sole = sole_height(m, zero, m.rest_root);
  for (int i = 0; i < frames; ++i) {
    const double t = i / kRate;
    const double e = window(t, 0.0, def.duration, def.ease);
    Pose pose(m);
    Isometry offset = Isometry::Identity();
    def.fn(t, e, pose, offset);
    Isometry root = m.rest_root * offset;
    if (def.grounded) root.translation().z() -= sole_height(m, pose.q(), root) - rest_sole;
    if (def.hop > 0) root.translation().z() += def.hop * e * def.hop_shape(t);
    out.times.push_back(t);
    out.positions.push_back(pose.q());
    out.root_poses.push_back(root);
  }
  out.validate();
  // The generator's own check: a motion outside the mannequin's limits is a defect here.
  for (int i = 0; i < frames; ++i) {
    for (size_t j = 0; j < m.joints.size(); ++j) {
      const auto& joint = m.joints[j];
      const double v = out.positions[static_cast<size_t>(i)][static_cast<Eigen::Index>(j)];
      if (v < joint.lower || v > joint.upper) {
        throw Error(fmt::format("default motion '{}': {} = {} rad at {} s is outside [{}, {}]",
                                def.name, joint.name, v, out.times[static_cast<size_t>(i)],
                                joint.lower, joint.upper));
      }
    }
  }
  return out;
}

std::vector<MotionDef> motion_definitions() {
  std::vector<MotionDef> defs;

  // Marching on the spot: knees up in turn, arms swinging against the legs, shoulders
  // counter-rotating, the pelvis swaying.
  defs.push_back(
      {"walk_in_place", false, 12.0, 1.5, true, 0, nullptr,
       [](double t, double e, Pose& p, Isometry& root) {
         const double f = 0.9, phi = 2 * kPi * f * t, c = std::cos(phi);
         const double lift_l = std::pow(0.5 * (1 - c), 2), lift_r = std::pow(0.5 * (1 + c), 2);
         for (const bool left : {true, false}) {
           const std::string s = left ? "left_" : "right_";
           const double lift = left ? lift_l : lift_r;
           p[s + "hip_flexion"] = e * 0.8 * lift;
           p[s + "knee_flexion"] = e * 1.4 * lift;
           p[s + "ankle_flexion"] = -e * 0.3 * lift;
         }
         p["left_shoulder_flexion"] = e * 0.35 * c;
         p["right_shoulder_flexion"] = -e * 0.35 * c;
         p["left_elbow_flexion"] = e * (0.3 + 0.2 * 0.5 * (1 + c));
         p["right_elbow_flexion"] = e * (0.3 + 0.2 * 0.5 * (1 - c));
         p.both("shoulder_abduction", -e * 0.15);
         p["thoracic_twist"] = -e * 0.08 * c;
         p["neck_twist"] = e * 0.05 * c;
         root = rpy_translation(e * 0.03 * (lift_r - lift_l), 0, e * 0.05 * c, Vec3::Zero());
       }});

  // Arms raised forward (the right a little behind the left), then sideways with the palms
  // turning up; the back leans slightly with the arms overhead.
  defs.push_back({"arm_raises", false, 10.0, 1.0, true, 0, nullptr,
                  [](double t, double e, Pose& p, Isometry&) {
                    const double f = 0.2;
                    const double fwd_l = raised(t, f), fwd_r = raised(t - 0.4, f);
                    const double side = raised(t, f, kPi / 2);
                    p["left_shoulder_flexion"] = e * 1.5 * fwd_l;
                    p["right_shoulder_flexion"] = e * 1.5 * fwd_r;
                    p.both("shoulder_abduction", e * 1.3 * side);
                    p.both("shoulder_rotation", e * 0.3 * side);
                    p.both("elbow_flexion", e * (0.15 + 0.2 * side));
                    p.both("wrist_flexion", e * 0.2 * fwd_l);
                    p["thoracic_flexion"] = -e * 0.08 * fwd_l;
                    p["neck_flexion"] = -e * 0.1 * fwd_l;
                  }});

  // Upper body turning left and right, arms swinging around it, the head following late.
  defs.push_back({"torso_twist", false, 10.0, 1.2, true, 0, nullptr,
                  [](double t, double e, Pose& p, Isometry&) {
                    const double f = 0.3, w = std::sin(2 * kPi * f * t);
                    p["lumbar_twist"] = e * 0.3 * w;
                    p["thoracic_twist"] = e * 0.3 * w;
                    p["neck_twist"] = e * 0.25 * std::sin(2 * kPi * f * t - 0.5);
                    p["lumbar_lateral"] = e * 0.05 * std::sin(4 * kPi * f * t);
                    p["left_shoulder_flexion"] = -e * 0.5 * w;
                    p["right_shoulder_flexion"] = e * 0.5 * w;
                    p.both("shoulder_abduction", e * 0.25);
                    p.both("elbow_flexion", e * (0.4 + 0.3 * w * w));
                  }});

  // Two bows: the pelvis tips forward about the hip axis (the legs stay upright), the spine
  // and neck curl, the arms hang forward.
  defs.push_back(
      {"bow", false, 8.0, 1.0, true, 0, nullptr, [](double t, double e, Pose& p, Isometry& root) {
         const double b = e * raised(t, 0.25);
         const double pitch = 0.55 * b;
         p.both("hip_flexion", pitch);
         p.both("knee_flexion", 0.08 * b);
         p["lumbar_flexion"] = 0.35 * b;
         p["thoracic_flexion"] = 0.3 * b;
         p["neck_flexion"] = 0.25 * b;
         p["head_flexion"] = 0.1 * b;
         p.both("shoulder_flexion", 0.9 * b);
         p.both("elbow_flexion", 0.15 * b);
         const Vec3 hips(0, 0, -0.07);  // the hip axis in the pelvis frame
         Isometry pivot = Isometry::Identity();
         pivot.linear() = Eigen::AngleAxisd(pitch, Vec3::UnitY()).toRotationMatrix();
         pivot.translation() = hips - pivot.linear() * hips;
         root = pivot;
       }});

  // Side bends, the arm on the far side reaching over the head.
  defs.push_back({"side_stretch", false, 10.0, 1.0, true, 0, nullptr,
                  [](double t, double e, Pose& p, Isometry&) {
                    const double s = std::sin(2 * kPi * 0.2 * t);  // > 0: bending left
                    p["lumbar_lateral"] = e * 0.3 * s;
                    p["neck_lateral"] = e * 0.15 * s;
                    p["thoracic_flexion"] = e * 0.05 * s * s;
                    p["right_shoulder_abduction"] = e * 1.8 * std::pow(0.5 * (1 + s), 2);
                    p["left_shoulder_abduction"] = e * 1.8 * std::pow(0.5 * (1 - s), 2);
                    p.both("elbow_flexion", e * 0.2);
                  }});

  // Jumping jacks (held out): arms from the A-pose to overhead, legs spread, a hop at each
  // transition, knees soft on landing, soles kept flat by the ankles.
  {
    constexpr double f = 0.8;
    MotionDef d{"jumping_jacks",
                true,
                10.0,
                1.5,
                true,
                0.06,
                [](double t) { return std::pow(raised(t, 2 * f), 2); },
                [](double t, double e, Pose& p, Isometry&) {
                  const double open = raised(t, f), flight = std::pow(raised(t, 2 * f), 2);
                  const double land = 1 - raised(t, 2 * f);
                  p.both("shoulder_abduction", e * 2.1 * open);
                  p.both("shoulder_flexion", e * 0.15 * open);
                  p.both("elbow_flexion", e * (0.15 + 0.2 * open));
                  p.both("hip_abduction", e * 0.28 * open);
                  p.both("ankle_inversion", e * 0.28 * open);
                  p.both("knee_flexion", e * 0.3 * land);
                  p.both("hip_flexion", e * 0.15 * land);
                  p.both("ankle_flexion", -e * 0.35 * flight);
                }};
    defs.push_back(d);
  }

  // Fast swing (held out): quick upper-body turns with the arms flung around, faster than any
  // training motion.
  defs.push_back(
      {"fast_swing", true, 6.0, 1.0, true, 0, nullptr, [](double t, double e, Pose& p, Isometry&) {
         const double f = 0.8, w = std::sin(2 * kPi * f * t);
         p["lumbar_twist"] = e * 0.4 * w;
         p["thoracic_twist"] = e * 0.35 * w;
         p["neck_twist"] = e * 0.2 * std::sin(2 * kPi * f * t - 0.6);
         p["lumbar_flexion"] = e * 0.1 * raised(t, 2 * f);
         p["left_shoulder_flexion"] = -e * 0.85 * w;
         p["right_shoulder_flexion"] = e * 0.85 * w;
         p.both("shoulder_abduction", e * (0.3 + 0.25 * w * w));
         p["left_elbow_flexion"] = e * (0.3 + 0.4 * 0.5 * (1 - w));
         p["right_elbow_flexion"] = e * (0.3 + 0.4 * 0.5 * (1 + w));
       }});
  return defs;
}

}  // namespace

std::vector<JointMotion> make_default_motions() {
  const Mannequin m = make_mannequin();
  std::vector<JointMotion> out;
  for (const auto& def : motion_definitions()) out.push_back(generate(m, def));
  return out;
}

FrameMotion make_gripper_motion() {
  constexpr double kDuration = 12.0;
  FrameMotion out;
  out.name = "towel_wave_shake";
  out.rate_hz = kRate;
  const auto rest = gripper_rest_poses();
  for (const auto& [name, pose] : rest) out.frame_names.push_back(name);
  out.poses.resize(rest.size());
  const int frames = static_cast<int>(std::lround(kDuration * kRate)) + 1;
  for (int i = 0; i < frames; ++i) {
    const double t = i / kRate;
    out.times.push_back(t);
    // Wave (1-6.5 s): the grippers bob out of phase, so a wave runs along the top edge, and
    // move 4 cm towards each other each so the edge never stretches; they pitch with the wave.
    // Shake (6.5-11 s): both shake back and forth along x together, 2.5 Hz.
    const double wave = window(t, 1.0, 6.5, 1.0), shake = window(t, 6.5, 11.0, 0.6);
    for (size_t g = 0; g < rest.size(); ++g) {
      const double side = g == 0 ? 1.0 : -1.0;  // left gripper at +y
      const double phase = g == 0 ? 0.0 : -1.0;
      const double bob = std::sin(2 * kPi * 0.7 * t + phase);
      Vec3 d(0.04 * shake * std::sin(2 * kPi * 2.5 * t), -side * 0.04 * wave, 0.10 * wave * bob);
      Isometry pose = rest[g].second;
      pose.translation() += d;
      pose.linear() =
          pose.linear() * Eigen::AngleAxisd(0.25 * wave * bob, Vec3::UnitY()).toRotationMatrix();
      out.poses[g].push_back(pose);
    }
  }
  out.validate();
  return out;
}

}  // namespace hood_cloth::assets
