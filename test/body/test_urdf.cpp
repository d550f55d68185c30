// Loading URDF geometry (primitives, meshes, URIs) and the errors on bad URDFs.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "body_test_util.h"
#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

using test::closed_and_oriented;
using test::ScopedEnv;
using test::signed_volume;
using test::TempDir;

std::string robot(const std::string& body) { return "<robot name=\"r\">" + body + "</robot>"; }

BodyModel parse(const std::string& xml, const BodyLoadOptions& options = {},
                const std::string& base_dir = "") {
  return BodyModel::from_urdf_string(xml, base_dir, "test.urdf", options);
}

Eigen::RowVector3d extent_max(const BodyModel& b) {
  return b.local_vertices().colwise().maxCoeff();
}
Eigen::RowVector3d extent_min(const BodyModel& b) {
  return b.local_vertices().colwise().minCoeff();
}

// Runs `f`, expects a UrdfError whose message holds every one of `parts`.
template <typename F>
void expect_urdf_error(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no UrdfError thrown";
  } catch (const UrdfError& e) {
    for (const std::string& part : parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "'" << part << "' missing from: " << e.what();
    }
  }
}

const char* kTwoGeometries = R"(
  <link name="l">
    <visual><geometry><box size="1 1 1"/></geometry></visual>
    <collision><geometry><box size="2 2 2"/></geometry></collision>
  </link>)";

TEST(UrdfGeometry, CollisionIsPreferredOverVisualByDefault) {
  const BodyModel b = parse(robot(kTwoGeometries));
  EXPECT_EQ(b.num_vertices(), 8);
  EXPECT_TRUE(extent_max(b).isApprox(Eigen::RowVector3d(1, 1, 1)));
}

TEST(UrdfGeometry, VisualIsPreferredWhenAskedFor) {
  BodyLoadOptions options;
  options.prefer_collision = false;
  const BodyModel b = parse(robot(kTwoGeometries), options);
  EXPECT_EQ(b.num_vertices(), 8);
  EXPECT_TRUE(extent_max(b).isApprox(Eigen::RowVector3d(0.5, 0.5, 0.5)));
}

TEST(UrdfGeometry, TheOtherKindIsUsedWhenTheLinkHasOnlyThat) {
  const std::string only_visual = robot(
      R"(<link name="l"><visual><geometry><sphere radius="0.3"/></geometry></visual></link>)");
  const std::string only_collision = robot(
      R"(<link name="l"><collision><geometry><sphere radius="0.3"/></geometry></collision></link>)");
  BodyLoadOptions visual_first;
  visual_first.prefer_collision = false;
  EXPECT_NEAR(extent_max(parse(only_visual)).z(), 0.3, 1e-12);
  EXPECT_NEAR(extent_max(parse(only_collision, visual_first)).z(), 0.3, 1e-12);
}

TEST(UrdfGeometry, SeveralElementsAreMergedEachWithItsOrigin) {
  BodyLoadOptions options;
  options.primitive_segments = 8;
  const BodyModel b = parse(robot(R"(
    <link name="l">
      <collision><origin xyz="1 0 0"/><geometry><box size="0.2 0.4 0.6"/></geometry></collision>
      <collision>
        <origin xyz="0 0 2" rpy="1.5707963267948966 0 0"/>
        <geometry><cylinder radius="0.1" length="1.0"/></geometry>
      </collision>
      <collision><origin xyz="0 -3 0"/><geometry><sphere radius="0.5"/></geometry></collision>
    </link>)"),
                            options);
  const TriMesh box = make_box(Vec3(0.2, 0.4, 0.6));
  const TriMesh cyl = make_cylinder(0.1, 1.0, 8);
  const TriMesh sphere = make_sphere(0.5, 8);
  EXPECT_EQ(b.num_vertices(), box.num_vertices() + cyl.num_vertices() + sphere.num_vertices());
  EXPECT_EQ(b.faces().rows(), box.num_faces() + cyl.num_faces() + sphere.num_faces());
  EXPECT_TRUE(closed_and_oriented(b.faces()));
  // Rigid placement keeps each volume (and orientation).
  EXPECT_NEAR(signed_volume(b.local_vertices(), b.faces()),
              signed_volume(box.vertices, box.faces) + signed_volume(cyl.vertices, cyl.faces) +
                  signed_volume(sphere.vertices, sphere.faces),
              1e-12);
  // The box sits at x = 1; the cylinder (axis z) turned 90 deg about x lies along y at z = 2;
  // the sphere at y = -3.
  EXPECT_NEAR(extent_max(b).x(), 1.1, 1e-12);
  EXPECT_NEAR(extent_max(b).y(), 0.5, 1e-12);
  EXPECT_NEAR(extent_min(b).y(), -3.5, 1e-12);
  EXPECT_NEAR(extent_max(b).z(), 2.1, 1e-12);
  for (int v = 0; v < b.num_vertices(); ++v) {
    if (b.local_vertices()(v, 2) > 1.5) {
      EXPECT_NEAR(std::abs(b.local_vertices()(v, 1)), 0.5, 1e-12);
    }
  }
}

TEST(UrdfGeometry, CylinderAxisIsZAndSegmentsAreConfigurable) {
  BodyLoadOptions options;
  options.primitive_segments = 5;
  const BodyModel b =
      parse(robot(R"(<link name="l"><collision><geometry><cylinder radius="0.1" length="0.6"/>
               </geometry></collision></link>)"),
            options);
  EXPECT_EQ(b.faces().rows(), 4 * 5);
  EXPECT_NEAR(extent_max(b).z(), 0.3, 1e-12);
  EXPECT_NEAR(extent_min(b).z(), -0.3, 1e-12);
  EXPECT_LE(extent_max(b).x(), 0.1 + 1e-12);
}

TEST(UrdfGeometry, LinksWithoutGeometryAreFine) {
  const BodyModel b = parse(robot(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>)"));
  EXPECT_EQ(b.num_vertices(), 0);
  EXPECT_EQ(b.faces().rows(), 0);
  Points x(3, 3);
  b.pose(Eigen::VectorXd::Zero(1), Isometry::Identity(), x);
  EXPECT_EQ(x.rows(), 0);
}

// A unit cube OBJ under `dir`/`relative`.
std::string write_cube(const TempDir& dir, const std::string& relative) {
  return dir.write(relative, test::obj_text(make_box(Vec3(1, 1, 1))));
}

std::string mesh_link(const std::string& filename, const std::string& scale = "") {
  return robot(R"(<link name="shell"><collision><geometry><mesh filename=")" + filename + "\"" +
               (scale.empty() ? "" : " scale=\"" + scale + "\"") +
               "/></geometry></collision></link>");
}

TEST(UrdfMesh, RelativePathResolvesAgainstTheUrdfFolder) {
  TempDir dir;
  write_cube(dir, "robot/meshes/cube.obj");
  const std::string urdf = dir.write("robot/r.urdf", mesh_link("meshes/cube.obj"));
  const BodyModel b = BodyModel::from_urdf_file(urdf);
  EXPECT_EQ(b.num_vertices(), 8);
  EXPECT_TRUE(closed_and_oriented(b.faces()));
  EXPECT_NEAR(signed_volume(b.local_vertices(), b.faces()), 1.0, 1e-6);
}

TEST(UrdfMesh, NonUniformAndMirroringScalesKeepTheMeshOutward) {
  TempDir dir;
  write_cube(dir, "cube.obj");
  const BodyModel stretched = parse(mesh_link("cube.obj", "2 1 0.5"), {}, dir.path().string());
  EXPECT_TRUE(extent_max(stretched).isApprox(Eigen::RowVector3d(1, 0.5, 0.25), 1e-6));
  EXPECT_NEAR(signed_volume(stretched.local_vertices(), stretched.faces()), 1.0, 1e-6);
  const BodyModel mirrored = parse(mesh_link("cube.obj", "-1 2 1"), {}, dir.path().string());
  EXPECT_NEAR(signed_volume(mirrored.local_vertices(), mirrored.faces()), 2.0, 1e-6);
  const BodyModel small =
      parse(mesh_link("cube.obj", "0.001 0.001 0.001"), {}, dir.path().string());
  EXPECT_NEAR(extent_max(small).x(), 0.0005, 1e-9);
  expect_urdf_error([&] { parse(mesh_link("cube.obj", "1 0 1"), {}, dir.path().string()); },
                    {"test.urdf", "shell", "scale"});
}

TEST(UrdfMesh, OneFileInSeveralLinksAndScales) {
  TempDir dir;
  write_cube(dir, "cube.obj");
  const BodyModel b = parse(robot(R"(
    <link name="a"><collision><geometry><mesh filename="cube.obj"/></geometry></collision></link>
    <link name="b"><collision><geometry><mesh filename="cube.obj"/></geometry></collision></link>
    <link name="c"><collision><geometry><mesh filename="cube.obj" scale="2 2 2"/></geometry>
    </collision></link>
    <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
    <joint name="ac" type="fixed"><parent link="a"/><child link="c"/></joint>)"),
                            {}, dir.path().string());
  ASSERT_EQ(b.num_vertices(), 24);
  EXPECT_TRUE(closed_and_oriented(b.faces()));
  EXPECT_EQ(b.local_vertices().middleRows(0, 8), b.local_vertices().middleRows(8, 8));
  EXPECT_NEAR(signed_volume(b.local_vertices(), b.faces()), 1 + 1 + 8, 1e-5);
}

TEST(UrdfMesh, FileUriIsAbsolute) {
  TempDir dir;
  const std::string cube = write_cube(dir, "elsewhere/cube.obj");
  const BodyModel b = parse(mesh_link("file://" + cube), {}, "/nonexistent");
  EXPECT_EQ(b.num_vertices(), 8);
}

TEST(UrdfMesh, PackageUriUsesTheGivenPackagePaths) {
  TempDir dir;
  dir.write("my_robot/package.xml", "<package/>");
  write_cube(dir, "my_robot/meshes/cube.obj");
  BodyLoadOptions options;
  options.package_paths["my_robot"] = (dir.path() / "my_robot").string();
  const ScopedEnv no_search("ROS_PACKAGE_PATH", "");
  EXPECT_EQ(parse(mesh_link("package://my_robot/meshes/cube.obj"), options).num_vertices(), 8);
}

TEST(UrdfMesh, PackageUriSearchesRosPackagePath) {
  TempDir dir;
  dir.write("ws/src/group/my_robot/package.xml", "<package/>");
  write_cube(dir, "ws/src/group/my_robot/meshes/cube.obj");
  const ScopedEnv search("ROS_PACKAGE_PATH",
                         (dir.path() / "empty").string() + ":" + (dir.path() / "ws/src").string());
  EXPECT_EQ(parse(mesh_link("package://my_robot/meshes/cube.obj")).num_vertices(), 8);
}

TEST(UrdfErrors, MissingPackageNamesThePackageAndTheLink) {
  TempDir dir;
  const ScopedEnv search("ROS_PACKAGE_PATH", dir.path().string());
  expect_urdf_error([] { parse(mesh_link("package://no_such_pkg/meshes/cube.obj")); },
                    {"test.urdf", "link 'shell'", "package 'no_such_pkg' not found"});
}

TEST(UrdfErrors, MissingMeshFileNamesTheFileAndTheLink) {
  TempDir dir;
  const std::string urdf = dir.write("r.urdf", mesh_link("meshes/gone.stl"));
  expect_urdf_error([&] { BodyModel::from_urdf_file(urdf); },
                    {urdf, "link 'shell'", "gone.stl", "does not exist"});
  expect_urdf_error([&] { parse(mesh_link("file:///no/such/dir/gone.stl")); },
                    {"/no/such/dir/gone.stl", "does not exist"});
}

TEST(UrdfErrors, UnreadableMeshFileGivesTheMeshReason) {
  TempDir dir;
  dir.write("broken.obj", "this is not an obj file\nf 1 2 3\n");
  expect_urdf_error([&] { parse(mesh_link("broken.obj"), {}, dir.path().string()); },
                    {"test.urdf", "link 'shell'", "broken.obj"});
}

TEST(UrdfErrors, UnsupportedUriScheme) {
  expect_urdf_error([] { parse(mesh_link("http://example.com/cube.stl")); },
                    {"shell", "unsupported URI scheme 'http'"});
}

TEST(UrdfErrors, MalformedXmlGivesThePosition) {
  expect_urdf_error([] { parse("<robot name=\"r\">\n<link name=\"a\">\n</robot>"); },
                    {"test.urdf", "malformed XML at line"});
}

TEST(UrdfErrors, NotAUrdf) {
  expect_urdf_error([] { parse("<notarobot/>"); }, {"test.urdf", "invalid URDF", "robot"});
  expect_urdf_error([] { parse("<robot name=\"r\"/>"); }, {"test.urdf", "invalid URDF"});
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/><link name="b"/>)"));  // two roots
      },
      {"test.urdf", "invalid URDF"});
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/><link name="b"/>
          <joint name="j" type="fixed"><parent link="a"/><child link="b"/>
          <origin xyz="one two three"/></joint>)"));
      },
      {"test.urdf", "invalid URDF"});
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/><link name="b"/>
          <joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>)"));
      },
      {"test.urdf", "invalid URDF", "j"});  // revolute without <limit>
}

TEST(UrdfErrors, FloatingAndPlanarJointsAreRejectedByName) {
  for (const std::string type : {"floating", "planar"}) {
    expect_urdf_error(
        [&] {
          parse(robot(R"(<link name="world"/><link name="base"/>
            <joint name="free_joint" type=")" +
                      type + R"("><parent link="world"/><child link="base"/></joint>)"));
        },
        {"test.urdf", "joint 'free_joint'", type});
  }
}

// Found by fuzz_urdf: urdfdom rejected a joint loop but leaked the cycle of links it had built.
TEST(UrdfErrors, JointLoopsAndSecondParentsAreRejectedByName) {
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/><link name="b"/><link name="c"/>
          <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
          <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
          <joint name="cb" type="fixed"><parent link="c"/><child link="b"/></joint>)"));
      },
      {"test.urdf", "link 'b' is the child of two joints ('ab' and 'cb')"});
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/><link name="b"/>
          <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
          <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>)"));
      },
      {"test.urdf", "the joints form a loop through link 'a'"});
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/>
          <joint name="self" type="fixed"><parent link="a"/><child link="a"/></joint>)"));
      },
      {"test.urdf", "loop through link 'a' (joint 'self')"});
}

TEST(UrdfErrors, ZeroJointAxis) {
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="a"/><link name="b"/>
          <joint name="spin" type="continuous"><parent link="a"/><child link="b"/>
          <axis xyz="0 0 0"/></joint>)"));
      },
      {"test.urdf", "spin"});
}

TEST(UrdfErrors, BadPrimitiveSizeNamesTheLink) {
  expect_urdf_error(
      [] {
        parse(robot(R"(<link name="flat"><collision><geometry><box size="1 0 1"/></geometry>
          </collision></link>)"));
      },
      {"test.urdf", "link 'flat'", "box"});
  BodyLoadOptions options;
  options.primitive_segments = 2;
  expect_urdf_error([&] { parse(robot("<link name=\"a\"/>"), options); },
                    {"test.urdf", "primitive_segments"});
}

TEST(UrdfErrors, MissingUrdfFile) {
  expect_urdf_error([] { BodyModel::from_urdf_file("/no/such/robot.urdf"); },
                    {"/no/such/robot.urdf", "cannot open"});
}

}  // namespace
}  // namespace hood_cloth
