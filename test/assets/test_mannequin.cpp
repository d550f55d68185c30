// The default mannequin: kinematic tree, link meshes, the URDF as BodyModel and urdfdom read it.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "assets_test_util.h"
#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth::assets {
namespace {

TEST(Mannequin, TreeJointsAndLimits) {
  const Mannequin m = make_mannequin();
  ASSERT_EQ(m.joints.size() + 1, m.links.size());
  EXPECT_EQ(m.links[0].name, "pelvis");
  EXPECT_EQ(m.joints.size(), 33u);
  std::set<std::string> names;
  int with_geometry = 0;
  for (size_t i = 0; i < m.links.size(); ++i) {
    EXPECT_TRUE(names.insert(m.links[i].name).second) << m.links[i].name;
    with_geometry += m.links[i].has_geometry ? 1 : 0;
  }
  EXPECT_EQ(with_geometry, 17);
  for (size_t i = 0; i < m.joints.size(); ++i) {
    const auto& j = m.joints[i];
    EXPECT_TRUE(names.insert(j.name).second) << "joint name clashes: " << j.name;
    EXPECT_EQ(j.child, m.links[i + 1].name);
    const int parent = m.link_index(j.parent);
    EXPECT_GE(parent, 0);
    EXPECT_LT(parent, static_cast<int>(i + 1)) << j.name << ": parent after child";
    EXPECT_NEAR(j.axis.norm(), 1.0, 1e-12) << j.name;
    // The rest pose q = 0 lies strictly inside every range.
    EXPECT_LT(j.lower, 0.0) << j.name;
    EXPECT_GT(j.upper, 0.0) << j.name;
    EXPECT_GT(j.velocity_limit, 0.0) << j.name;
    EXPECT_FALSE(j.positive.empty()) << j.name;
  }
  // Joints the documentation names.
  for (const char* j : {"lumbar_twist", "left_shoulder_abduction", "right_elbow_flexion",
                        "left_knee_flexion", "right_ankle_inversion", "head_flexion"}) {
    EXPECT_GE(m.joint_index(j), 0) << j;
  }
  EXPECT_EQ(m.joint_index("no_such_joint"), -1);
  EXPECT_THROW(m.link_poses(Eigen::VectorXd::Zero(3), m.rest_root), Error);
}

TEST(Mannequin, PositiveAnglesMoveAsDocumented) {
  const Mannequin m = make_mannequin();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m.joints.size()));
  const auto rest = m.link_poses(zero, m.rest_root);
  // Moves `joint` by +0.3 rad and returns how far the origin of `link` moved (world).
  auto moved = [&](const std::string& joint, const std::string& link) {
    Eigen::VectorXd q = zero;
    q[m.joint_index(joint)] = 0.3;
    const int l = m.link_index(link);
    return Vec3(m.link_poses(q, m.rest_root)[l].translation() - rest[l].translation());
  };
  EXPECT_GT(moved("lumbar_flexion", "head").x(), 0.05);                // forward
  EXPECT_GT(moved("lumbar_lateral", "head").y(), 0.05);                // to the left
  EXPECT_GT(moved("left_shoulder_abduction", "left_hand").z(), 0.05);  // up and out
  EXPECT_GT(moved("left_shoulder_abduction", "left_hand").y(), 0.0);
  EXPECT_LT(moved("right_shoulder_abduction", "right_hand").y(), 0.0);
  EXPECT_GT(moved("right_shoulder_flexion", "right_hand").x(), 0.05);  // forward
  EXPECT_GT(moved("left_elbow_flexion", "left_hand").x(), 0.03);
  EXPECT_GT(moved("left_hip_flexion", "left_foot").x(), 0.1);
  EXPECT_GT(moved("right_hip_abduction", "right_foot").y() * -1, 0.1);
  EXPECT_LT(moved("left_knee_flexion", "left_foot").x(), -0.05);  // shin swings back
  // Turning to the left moves the right shoulder forward.
  EXPECT_GT(moved("lumbar_twist", "right_upper_arm").x(), 0.03);
  // Rest: arms 30 degrees out from the sides, hands hanging below the shoulders.
  const Vec3 shoulder = rest[m.link_index("left_upper_arm")].translation();
  const Vec3 wrist = rest[m.link_index("left_hand")].translation();
  EXPECT_NEAR(std::atan2(wrist.y() - shoulder.y(), shoulder.z() - wrist.z()), M_PI / 6, 1e-9);
}

TEST(Mannequin, LinkMeshesAreClosedAndModest) {
  const Mannequin m = make_mannequin();
  const auto meshes = mannequin_link_meshes(m);
  ASSERT_EQ(meshes.size(), m.links.size());
  int total = 0;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const std::string& name = m.links[i].name;
    if (!m.links[i].has_geometry) {
      EXPECT_EQ(meshes[i].num_vertices(), 0) << name;
      continue;
    }
    const TriMesh& mesh = meshes[i];
    total += mesh.num_vertices();
    EXPECT_GE(mesh.num_vertices(), 200) << name;
    EXPECT_LE(mesh.num_vertices(), 800) << name;
    TriMesh copy = mesh;
    MeshValidationOptions strict;
    strict.remove_degenerate = strict.remove_unreferenced = strict.fix_orientation = false;
    EXPECT_NO_THROW(validate_mesh(copy, name, strict));
    const MeshTopology topo = build_topology(mesh);
    for (const auto& e : topo.edges) ASSERT_TRUE(e.interior()) << name << ": open edge";
    EXPECT_GT(mass_properties(mesh, 1000.0, name).volume, 0.0) << name << ": inward";
    // Smooth: neighbouring faces bend by less than 40 degrees.
    const Points n = [&] {
      Points out(mesh.num_faces(), 3);
      for (int f = 0; f < mesh.num_faces(); ++f) {
        const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                   c = mesh.vertices.row(mesh.faces(f, 2));
        out.row(f) = (b - a).cross(c - a).normalized();
      }
      return out;
    }();
    double worst = 1;
    for (const auto& e : topo.edges) worst = std::min(worst, n.row(e.face0).dot(n.row(e.face1)));
    EXPECT_GT(worst, std::cos(40.0 * M_PI / 180.0)) << name;
  }
  EXPECT_GE(total, 5000);
  EXPECT_LE(total, 10000);
}

TEST(MannequinUrdf, ParsesWithBodyModelAndMatchesItsOwnKinematics) {
  const Mannequin m = make_mannequin();
  const BodyModel& body = test::mannequin_body();
  EXPECT_EQ(body.name(), "hood_mannequin");
  EXPECT_EQ(body.root_link(), "pelvis");
  EXPECT_EQ(body.link_names().size(), m.links.size());
  ASSERT_EQ(body.joints().size(), m.joints.size());
  for (const auto& j : m.joints) {
    const int i = body.joint_index(j.name);
    ASSERT_GE(i, 0) << j.name;
    const BodyJoint& bj = body.joints()[static_cast<size_t>(i)];
    EXPECT_EQ(bj.type, "revolute");
    EXPECT_NEAR(bj.lower, j.lower, 1e-6);
    EXPECT_NEAR(bj.upper, j.upper, 1e-6);
    EXPECT_NEAR(bj.velocity_limit, j.velocity_limit, 1e-6);
  }
  // 17 links carry a mesh.
  std::set<int> meshed(body.vertex_link().begin(), body.vertex_link().end());
  EXPECT_EQ(meshed.size(), 17u);
  int vertices = 0;
  for (const auto& mesh : mannequin_link_meshes(m)) vertices += mesh.num_vertices();
  EXPECT_EQ(body.num_vertices(), vertices);  // STL round trip re-welds every vertex

  // Forward kinematics agree with the mannequin's own at a pose that moves every joint.
  Eigen::VectorXd q(static_cast<Eigen::Index>(m.joints.size())), qb(q.size());
  for (size_t i = 0; i < m.joints.size(); ++i) {
    const auto& j = m.joints[i];
    q[static_cast<Eigen::Index>(i)] =
        j.lower + (j.upper - j.lower) * (0.2 + 0.6 * std::fmod(0.37 * i, 1.0));
  }
  for (size_t i = 0; i < m.joints.size(); ++i) {
    qb[body.joint_index(m.joints[i].name)] = q[static_cast<Eigen::Index>(i)];
  }
  Isometry root = m.rest_root;
  root.linear() = Eigen::AngleAxisd(0.4, Vec3(0.2, 0.3, 1).normalized()).toRotationMatrix();
  const auto ours = m.link_poses(q, root);
  const auto theirs = body.link_poses(qb, root);
  for (size_t l = 0; l < m.links.size(); ++l) {
    const int b = body.link_index(m.links[l].name);
    ASSERT_GE(b, 0) << m.links[l].name;
    EXPECT_LT((ours[l].matrix() - theirs[static_cast<size_t>(b)].matrix()).cwiseAbs().maxCoeff(),
              1e-5)
        << m.links[l].name;
  }
}

TEST(MannequinUrdf, AdultProportionsAtRest) {
  const Mannequin m = make_mannequin();
  const BodyModel& body = test::mannequin_body();
  Points x;
  body.pose(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size())), m.rest_root, x);
  const Vec3 lo = x.colwise().minCoeff(), hi = x.colwise().maxCoeff();
  EXPECT_NEAR(lo.z(), 0.0, 0.002);  // standing on the floor
  EXPECT_GT(hi.z(), 1.68);
  EXPECT_LT(hi.z(), 1.74);
  EXPECT_NEAR(lo.y(), -hi.y(), 1e-6);  // symmetric
  EXPECT_GT(hi.y(), 0.5);              // A-pose: the hands 0.5-0.6 m out
  EXPECT_LT(hi.y(), 0.6);
  EXPECT_GT(hi.x() - lo.x(), 0.25);  // heel to toe
  EXPECT_LT(hi.x() - lo.x(), 0.32);
}

TEST(MannequinUrdf, InertialsForGeometricLinksOnly) {
  const Mannequin m = make_mannequin();
  std::ostringstream xml;
  xml << mannequin_urdf(m, mannequin_link_meshes(m));
  const auto model = urdf::parseURDF(xml.str());
  ASSERT_TRUE(model);
  double total = 0;
  for (const auto& l : m.links) {
    const auto link = model->getLink(l.name);
    ASSERT_TRUE(link) << l.name;
    if (!l.has_geometry) {
      EXPECT_FALSE(link->inertial) << l.name;
      EXPECT_FALSE(link->visual) << l.name;
      continue;
    }
    ASSERT_TRUE(link->inertial) << l.name;
    ASSERT_TRUE(link->visual && link->collision) << l.name;
    const auto& in = *link->inertial;
    EXPECT_GT(in.mass, 0.3) << l.name;
    total += in.mass;
    Mat3 inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << l.name;
    // Principal moments obey the triangle inequality (a physical solid).
    const Vec3 p = eig.eigenvalues();
    EXPECT_LE(p[2], p[0] + p[1] + 1e-12) << l.name;
    const auto* mesh = dynamic_cast<const urdf::Mesh*>(link->visual->geometry.get());
    ASSERT_TRUE(mesh) << l.name;
    EXPECT_EQ(mesh->filename, std::string(kMannequinMeshUri) + l.name + ".stl");
  }
  // An adult of 1.7 m (link solids overlap at the joints, so a little over a real body).
  EXPECT_GT(total, 55.0);
  EXPECT_LT(total, 95.0);
}

TEST(MannequinUrdf, WriteMannequinIsDeterministic) {
  test::TempDir a, b;
  write_mannequin(a.path().string(), "meshes/");
  write_mannequin(b.path().string(), "meshes/");
  auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(a.path())) {
    if (!entry.is_regular_file()) continue;
    const auto rel = std::filesystem::relative(entry.path(), a.path());
    EXPECT_EQ(read(entry.path()), read(b.path() / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 18);  // URDF + 17 meshes
  // Relative mesh URIs resolve against the URDF's folder.
  const BodyModel body = BodyModel::from_urdf_file((a.path() / "mannequin.urdf").string());
  EXPECT_EQ(body.joints().size(), 33u);
}

}  // namespace
}  // namespace hood_cloth::assets
