#include "hood_cloth/assets/mannequin.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth::assets {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A capsule between two points of the link frame (radius r0 at p0, r1 at p1), scaled in its
// own frame (x, y across the axis, z along it) before placement.
CapsuleShape capsule_between(const Vec3& p0, const Vec3& p1, double r0, double r1,
                             const Vec3& scale = Vec3::Ones()) {
  CapsuleShape s;
  const Vec3 d = p1 - p0;
  s.length = d.norm() / scale.z();
  s.radius0 = r0;
  s.radius1 = r1;
  s.scale = scale;
  s.placement = Isometry::Identity();
  // The shortest rotation taking +z to the axis; straight down is a half turn about x (so the
  // scale's x and y stay along the link's x and y), which FromTwoVectors leaves unspecified.
  if (d.normalized().z() < -1 + 1e-12) {
    s.placement.linear() = Eigen::AngleAxisd(kPi, Vec3::UnitX()).toRotationMatrix();
  } else {
    s.placement.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), d).toRotationMatrix();
  }
  s.placement.translation() = p0;
  return s;
}

// A vertical capsule (axis +z) with its lower sphere centre at `bottom`, scaled per axis about
// that centre: elliptical sections and flattened caps for the torso.
CapsuleShape vertical_capsule(const Vec3& bottom, double length, double r0, double r1,
                              const Vec3& scale) {
  CapsuleShape s;
  s.length = length;
  s.radius0 = r0;
  s.radius1 = r1;
  s.scale = scale;
  s.placement = Isometry::Identity();
  s.placement.translation() = bottom;
  return s;
}

CapsuleShape ellipsoid(const Vec3& centre, const Vec3& semi_axes) {
  CapsuleShape s;
  s.length = 0;
  s.radius0 = s.radius1 = 1.0;
  s.scale = semi_axes;
  s.placement = Isometry::Identity();
  s.placement.translation() = centre;
  return s;
}

Isometry translation(double x, double y, double z) {
  Isometry t = Isometry::Identity();
  t.translation() = Vec3(x, y, z);
  return t;
}

struct Builder {
  Mannequin m;

  void link(const std::string& name, const CapsuleShape& shape, double edge) {
    MannequinLink l;
    l.name = name;
    l.has_geometry = true;
    l.shape = shape;
    l.edge_length = edge;
    m.links.push_back(l);
  }
  // A chain of single-axis joints from `parent` to the geometric link `child` (added next by
  // the caller): one massless link per intermediate axis.
  struct Axis {
    std::string joint;
    Vec3 axis;
    double lower, upper;
    std::string positive;
  };
  void chain(const std::string& parent, const std::string& child, const Isometry& origin,
             const std::vector<Axis>& axes, double velocity, double effort) {
    std::string from = parent;
    for (size_t i = 0; i < axes.size(); ++i) {
      const bool last = i + 1 == axes.size();
      MannequinJoint j;
      j.name = axes[i].joint;
      j.parent = from;
      j.child = last ? child : axes[i].joint + "_link";
      j.origin = i == 0 ? origin : Isometry::Identity();
      j.axis = axes[i].axis;
      j.lower = axes[i].lower;
      j.upper = axes[i].upper;
      j.velocity_limit = velocity;
      j.effort_limit = effort;
      j.positive = axes[i].positive;
      m.joints.push_back(j);
      if (!last) {
        MannequinLink l;
        l.name = j.child;
        m.links.push_back(l);
      }
      from = j.child;
    }
  }
};

}  // namespace

int Mannequin::link_index(const std::string& link) const {
  for (size_t i = 0; i < links.size(); ++i) {
    if (links[i].name == link) return static_cast<int>(i);
  }
  return -1;
}

int Mannequin::joint_index(const std::string& joint) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint) return static_cast<int>(i);
  }
  return -1;
}

std::vector<std::string> Mannequin::joint_names() const {
  std::vector<std::string> names;
  for (const auto& j : joints) names.push_back(j.name);
  return names;
}

std::vector<Isometry> Mannequin::link_poses(const Eigen::VectorXd& q, const Isometry& root) const {
  if (q.size() != static_cast<Eigen::Index>(joints.size())) {
    throw Error(fmt::format("mannequin '{}': {} joint positions for {} joints", name, q.size(),
                            joints.size()));
  }
  std::vector<Isometry> poses(links.size(), root);
  for (size_t i = 0; i < joints.size(); ++i) {
    const auto& j = joints[i];
    const int parent = link_index(j.parent);
    poses[i + 1] = poses[static_cast<size_t>(parent)] * j.origin *
                   Eigen::AngleAxisd(q[static_cast<Eigen::Index>(i)], j.axis);
  }
  return poses;
}

Mannequin make_mannequin() {
  // Proportions of an adult of 1.71 m: hip joints at 0.88 m, knees 0.47 m, ankles 0.07 m,
  // shoulder joints 1.40 m, neck base 1.45 m, top of the head 1.71 m.
  Builder b;
  b.m.rest_root = translation(0, 0, 0.95);
  const Vec3 up = Vec3::UnitZ();
  const Vec3 fwd = Vec3::UnitX(), back = -Vec3::UnitX(), left = Vec3::UnitY(),
             right = -Vec3::UnitY();

  // Torso: vertical capsules with elliptical sections (deeper than wide) and flattened caps.
  // Each torso joint sits inside the overlap of the two solids it connects.
  b.link("pelvis", vertical_capsule({-0.01, 0, -0.07}, 0.22, 0.17, 0.14, {0.65, 1.0, 0.47}), 0.026);
  b.chain("pelvis", "abdomen", translation(0, 0, 0.10),
          {{"lumbar_flexion", left, -0.4, 0.9, "bends the upper body forward"},
           {"lumbar_lateral", back, -0.4, 0.4, "bends the upper body to the left"},
           {"lumbar_twist", up, -0.6, 0.6, "turns the upper body to the left"}},
          5.0, 300.0);
  b.link("abdomen", vertical_capsule({0, 0, 0}, 0.2, 0.135, 0.14, {0.72, 1.0, 0.6}), 0.025);
  b.chain("abdomen", "chest", translation(0, 0, 0.20),
          {{"thoracic_flexion", left, -0.3, 0.6, "bends the chest forward"},
           {"thoracic_twist", up, -0.5, 0.5, "turns the chest to the left"}},
          5.0, 300.0);
  b.link("chest", vertical_capsule({0, 0, 0}, 0.12, 0.13, 0.155, {0.71, 1.0, 0.75}), 0.026);
  b.chain("chest", "neck", translation(0, 0, 0.20),
          {{"neck_flexion", left, -0.8, 0.8, "bends the neck forward"},
           {"neck_lateral", back, -0.6, 0.6, "tilts the neck to the left"},
           {"neck_twist", up, -1.2, 1.2, "turns the head to the left"}},
          5.0, 30.0);
  b.link("neck", capsule_between({0, 0, -0.02}, {0, 0, 0.08}, 0.055, 0.05), 0.017);
  b.chain("neck", "head", translation(0, 0, 0.10),
          {{"head_flexion", left, -0.4, 0.4, "nods the head forward"}}, 5.0, 30.0);
  b.link("head", ellipsoid({0.015, 0, 0.05}, {0.095, 0.078, 0.11}), 0.021);

  for (const int side : {1, -1}) {
    const std::string s = side > 0 ? "left_" : "right_";
    const Vec3 outwards = side > 0 ? fwd : back;  // abduction axis: +x lifts the left arm/leg
    // Arms: the A-pose (30 degrees of abduction) is built into the shoulder origin, so q = 0 is
    // the rest pose; the arm hangs along its link's -z.
    Isometry shoulder = translation(0, side * 0.18, 0.15);
    shoulder.linear() = Eigen::AngleAxisd(side * kPi / 6, fwd).toRotationMatrix();
    b.chain("chest", s + "upper_arm", shoulder,
            {{s + "shoulder_abduction", outwards, -0.5, 2.6, "raises the arm sideways"},
             {s + "shoulder_flexion", right, -0.9, 2.8, "swings the arm forward"},
             {s + "shoulder_rotation", side * up, -1.3, 1.3, "rotates the arm outwards"}},
            10.0, 100.0);
    b.link(s + "upper_arm", capsule_between({0, 0, 0}, {0, 0, -0.29}, 0.05, 0.04), 0.019);
    b.chain(s + "upper_arm", s + "forearm", translation(0, 0, -0.29),
            {{s + "elbow_flexion", right, -0.05, 2.5, "bends the elbow"}}, 10.0, 60.0);
    b.link(s + "forearm", capsule_between({0, 0, 0}, {0, 0, -0.25}, 0.04, 0.03), 0.017);
    // Palms face the thighs: the hand is flat across the link's y axis.
    b.chain(s + "forearm", s + "hand", translation(0, 0, -0.25),
            {{s + "wrist_flexion", -outwards, -1.2, 1.2, "bends the hand towards the palm"},
             {s + "wrist_deviation", right, -0.6, 0.35, "bends the hand towards the thumb"}},
            10.0, 20.0);
    b.link(s + "hand", capsule_between({0, 0, -0.04}, {0, 0, -0.135}, 0.04, 0.035, {1.1, 0.6, 1.0}),
           0.008);
    // Legs.
    b.chain("pelvis", s + "thigh", translation(0, side * 0.085, -0.07),
            {{s + "hip_flexion", right, -0.5, 2.0, "swings the thigh forward"},
             {s + "hip_abduction", outwards, -0.5, 0.8, "spreads the leg outwards"},
             {s + "hip_rotation", side * up, -0.7, 0.7, "rotates the leg outwards"}},
            10.0, 300.0);
    b.link(s + "thigh", capsule_between({0, 0, 0}, {0, 0, -0.41}, 0.08, 0.055), 0.021);
    b.chain(s + "thigh", s + "shin", translation(0, 0, -0.41),
            {{s + "knee_flexion", left, -0.05, 2.4, "bends the knee"}}, 10.0, 150.0);
    b.link(s + "shin", capsule_between({0, 0, 0}, {0, 0, -0.40}, 0.052, 0.035), 0.019);
    b.chain(s + "shin", s + "foot", translation(0, 0, -0.40),
            {{s + "ankle_flexion", right, -0.8, 0.35, "raises the toes"},
             {s + "ankle_inversion", -outwards, -0.35, 0.5, "turns the sole inwards"}},
            10.0, 150.0);
    // Heel and toe spheres touch the floor (z = -0.07 in the ankle frame); the foot is wider
    // than high.
    b.link(s + "foot",
           capsule_between({-0.025, 0, -0.035}, {0.15, 0, -0.042}, 0.035, 0.028, {1.0, 1.35, 1.0}),
           0.015);
  }
  return b.m;
}

std::vector<TriMesh> mannequin_link_meshes(const Mannequin& mannequin) {
  std::vector<TriMesh> meshes(mannequin.links.size());
  for (size_t i = 0; i < mannequin.links.size(); ++i) {
    const auto& l = mannequin.links[i];
    if (l.has_geometry) meshes[i] = tessellate_capsule(l.shape, l.edge_length, l.name);
  }
  return meshes;
}

std::string mannequin_urdf(const Mannequin& m, const std::vector<TriMesh>& meshes,
                           const std::string& mesh_uri_prefix) {
  if (meshes.size() != m.links.size()) {
    throw Error(fmt::format("mannequin '{}': {} meshes for {} links", m.name, meshes.size(),
                            m.links.size()));
  }
  // Rounded to the printed micrometre first, so the file never shows "-0.000000".
  auto clean = [](double v) { return std::round(v * 1e6) / 1e6 + 0.0; };
  auto vec = [&](const Vec3& v) {
    return fmt::format("{:.6f} {:.6f} {:.6f}", clean(v.x()), clean(v.y()), clean(v.z()));
  };
  auto rpy = [](const Mat3& r) {
    // URDF fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
    const double roll = std::atan2(r(2, 1), r(2, 2));
    const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
    const double yaw = std::atan2(r(1, 0), r(0, 0));
    return fmt::format("{:.9f} {:.9f} {:.9f}", roll + 0.0, pitch + 0.0, yaw + 0.0);
  };
  std::string x;
  x += "<?xml version=\"1.0\"?>\n";
  x += "<!-- Generated by hood_cloth::assets::write_mannequin(); do not edit. Adult humanoid\n";
  x += "     mannequin, REP-103 (x forward, y left, z up), root link pelvis at (0, 0, 0.95) in\n";
  x += "     the rest pose q = 0 (upright, arms in a 30 degree A-pose). Inertials: uniform\n";
  x += fmt::format("     density {} kg/m^3 over each link mesh. Joints (positive angle):\n",
                   m.density);
  for (const auto& j : m.joints) x += fmt::format("       {:26} {}\n", j.name, j.positive);
  x += "-->\n";
  x += fmt::format("<robot name=\"{}\">\n", m.name);
  x += "  <material name=\"mannequin_grey\"><color rgba=\"0.72 0.72 0.75 1\"/></material>\n";
  for (size_t i = 0; i < m.links.size(); ++i) {
    const auto& l = m.links[i];
    if (!l.has_geometry) {
      x += fmt::format("  <link name=\"{}\"/>\n", l.name);
      continue;
    }
    if (meshes[i].num_faces() == 0) {
      throw Error(fmt::format("mannequin '{}': link '{}' has an empty mesh", m.name, l.name));
    }
    const MassProperties mp = mass_properties(meshes[i], m.density, l.name);
    const std::string uri = mesh_uri_prefix + l.name + ".stl";
    x += fmt::format("  <link name=\"{}\">\n", l.name);
    x += "    <inertial>\n";
    x += fmt::format("      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n", vec(mp.com));
    x += fmt::format("      <mass value=\"{:.6f}\"/>\n", mp.mass);
    // Products of inertia that only round-off makes non-zero (symmetric links) print as 0.
    Mat3 I = mp.inertia;
    const double negligible = 1e-9 * I.trace();
    I = I.unaryExpr([&](double v) { return std::abs(v) < negligible ? 0.0 : v; });
    x += fmt::format(
        "      <inertia ixx=\"{:.9g}\" ixy=\"{:.9g}\" ixz=\"{:.9g}\" iyy=\"{:.9g}\" iyz=\"{:.9g}\" "
        "izz=\"{:.9g}\"/>\n",
        I(0, 0), I(0, 1), I(0, 2), I(1, 1), I(1, 2), I(2, 2));
    x += "    </inertial>\n";
    for (const char* tag : {"visual", "collision"}) {
      x += fmt::format("    <{}>\n", tag);
      x += "      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n";
      x += fmt::format("      <geometry><mesh filename=\"{}\"/></geometry>\n", uri);
      // A neutral colour: without one rviz draws the body red, which reads as an error.
      if (std::string(tag) == "visual") x += "      <material name=\"mannequin_grey\"/>\n";
      x += fmt::format("    </{}>\n", tag);
    }
    x += "  </link>\n";
  }
  for (const auto& j : m.joints) {
    x += fmt::format("  <joint name=\"{}\" type=\"revolute\">\n", j.name);
    x += fmt::format("    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n", j.parent, j.child);
    x += fmt::format("    <origin xyz=\"{}\" rpy=\"{}\"/>\n", vec(j.origin.translation()),
                     rpy(j.origin.rotation()));
    x += fmt::format("    <axis xyz=\"{}\"/>\n", vec(j.axis));
    x += fmt::format(
        "    <limit lower=\"{:.6f}\" upper=\"{:.6f}\" velocity=\"{:.3f}\" effort=\"{:.3f}\"/>\n",
        j.lower, j.upper, j.velocity_limit, j.effort_limit);
    x += "  </joint>\n";
  }
  x += "</robot>\n";
  return x;
}

void write_mannequin(const std::string& out_dir, const std::string& mesh_uri_prefix) {
  namespace fs = std::filesystem;
  const Mannequin m = make_mannequin();
  const auto meshes = mannequin_link_meshes(m);
  const fs::path mesh_dir = fs::path(out_dir) / "meshes";
  std::error_code ec;
  fs::create_directories(mesh_dir, ec);
  if (ec) throw Error(fmt::format("{}: cannot create folder: {}", mesh_dir.string(), ec.message()));
  for (size_t i = 0; i < m.links.size(); ++i) {
    if (m.links[i].has_geometry)
      save_mesh(meshes[i], (mesh_dir / (m.links[i].name + ".stl")).string());
  }
  const fs::path urdf = fs::path(out_dir) / "mannequin.urdf";
  std::ofstream out(urdf, std::ios::binary);
  out << mannequin_urdf(m, meshes, mesh_uri_prefix);
  out.close();
  if (!out) throw Error(fmt::format("{}: cannot write the URDF", urdf.string()));
}

}  // namespace hood_cloth::assets
