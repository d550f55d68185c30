// The parts of cloth_node that need no ROS master: body input checks, message filling, scene
// edits.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>
#include <string>

#include "../common/temp_dir.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/ros/body_input.h"
#include "hood_cloth/ros/msg_conversions.h"
#include "hood_cloth/ros/scene_edit.h"

namespace hood_cloth {
namespace {

using testing::TempDir;

const char* const kUrdf = R"(<?xml version="1.0"?>
<robot name="two">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
  <link name="wheel"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="arm"/><child link="wheel"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/></joint>
</robot>)";

sensor_msgs::JointState joint_state(std::vector<std::string> names, std::vector<double> q) {
  sensor_msgs::JointState js;
  js.name = std::move(names);
  js.position = std::move(q);
  return js;
}

TEST(JointStateMerger, MergesPartialMessagesAndReportsWhatItIgnores) {
  const BodyModel body = BodyModel::from_urdf_string(kUrdf, "", "two");
  JointStateMerger merger(body);
  const int shoulder = body.joint_index("shoulder"), spin = body.joint_index("spin");

  auto check = merger.merge(joint_state({"shoulder"}, {0.5}));
  EXPECT_TRUE(check.usable);
  EXPECT_NE(check.problem.find("never given so far (held at 0): spin"), std::string::npos)
      << check.problem;
  EXPECT_DOUBLE_EQ(merger.positions()[shoulder], 0.5);

  check = merger.merge(joint_state({"spin", "gripper"}, {1.0, 0.3}));
  EXPECT_TRUE(check.usable);
  EXPECT_NE(check.problem.find("unknown joints ignored: gripper"), std::string::npos);
  EXPECT_EQ(check.problem.find("never given"), std::string::npos);
  EXPECT_DOUBLE_EQ(merger.positions()[shoulder], 0.5);  // kept from the first message
  EXPECT_DOUBLE_EQ(merger.positions()[spin], 1.0);

  check = merger.merge(joint_state({"shoulder"}, {std::nan("")}));
  EXPECT_TRUE(check.usable);
  EXPECT_NE(check.problem.find("non-finite positions ignored (last value kept): shoulder"),
            std::string::npos);
  EXPECT_DOUBLE_EQ(merger.positions()[shoulder], 0.5);

  check = merger.merge(joint_state({"shoulder", "spin"}, {0.1}));
  EXPECT_FALSE(check.usable);
  EXPECT_NE(check.problem.find("2 joint names but 1 positions"), std::string::npos);
  EXPECT_DOUBLE_EQ(merger.positions()[shoulder], 0.5);
  EXPECT_TRUE(merger.merge(joint_state({"shoulder"}, {0.7})).problem.empty());
}

TEST(JointStateMerger, UnwrapsContinuousJoints) {
  const BodyModel body = BodyModel::from_urdf_string(kUrdf, "", "two");
  JointStateMerger merger(body);
  const int spin = body.joint_index("spin");
  merger.merge(joint_state({"spin", "shoulder"}, {3.1, 0.0}));
  merger.merge(joint_state({"spin"}, {-3.1}));  // wrapped to [-pi, pi] by the publisher
  EXPECT_NEAR(merger.positions()[spin], 2 * M_PI - 3.1, 1e-12);
  merger.clear();
  merger.merge(joint_state({"spin"}, {-3.1}));
  EXPECT_DOUBLE_EQ(merger.positions()[spin], -3.1);
}

// Found by fuzz_body_input: two finite values far apart (-1e308, then 1e308) unwrapped to -inf,
// and the body could no longer be posed.
TEST(JointStateMerger, UnwrappingFarApartValuesStaysFinite) {
  const BodyModel body = BodyModel::from_urdf_string(kUrdf, "", "two");
  JointStateMerger merger(body);
  const int spin = body.joint_index("spin");
  merger.merge(joint_state({"spin"}, {-1e308}));
  const auto check = merger.merge(joint_state({"spin"}, {1e308}));
  EXPECT_TRUE(check.usable);
  EXPECT_DOUBLE_EQ(merger.positions()[spin], 1e308);
  EXPECT_TRUE(merger.positions().allFinite());
}

BodyMesh body_mesh(int n, std::vector<uint32_t> triangles) {
  BodyMesh m;
  for (int i = 0; i < n; ++i) {
    geometry_msgs::Point p;
    p.x = i;
    p.y = 2 * i;
    p.z = 1;
    m.vertices.push_back(p);
  }
  m.triangles = std::move(triangles);
  return m;
}

TEST(ReadBodyMesh, FirstMessageSetsTheTopologyLaterOnesKeepIt) {
  Points x;
  Triangles faces;
  EXPECT_FALSE(read_body_mesh(body_mesh(4, {}), 0, x, faces).usable);  // no topology yet
  auto check = read_body_mesh(body_mesh(4, {0, 1, 2, 0, 2, 3}), 0, x, faces);
  ASSERT_TRUE(check.usable) << check.problem;
  ASSERT_EQ(faces.rows(), 2);
  EXPECT_EQ(faces(1, 2), 3);
  ASSERT_EQ(x.rows(), 4);
  EXPECT_DOUBLE_EQ(x(3, 1), 6.0);
  EXPECT_TRUE(read_body_mesh(body_mesh(4, {}), 4, x, faces).usable);
  EXPECT_TRUE(read_body_mesh(body_mesh(4, {0, 1, 2, 0, 2, 3}), 4, x, faces).usable);
}

TEST(ReadBodyMesh, BadMessagesAreRejectedAndNamed) {
  Points x;
  Triangles faces;
  ASSERT_TRUE(read_body_mesh(body_mesh(4, {0, 1, 2, 0, 2, 3}), 0, x, faces).usable);
  const Points before = x;
  auto check = read_body_mesh(body_mesh(4, {0, 1, 2, 0, 2, 7}), 4, x, faces);
  EXPECT_FALSE(check.usable);
  EXPECT_NE(check.problem.find("triangle 1 has vertex index 7, out of range (4 vertices)"),
            std::string::npos)
      << check.problem;
  check = read_body_mesh(body_mesh(4, {0, 1}), 4, x, faces);
  EXPECT_NE(check.problem.find("not a multiple of 3"), std::string::npos);
  check = read_body_mesh(body_mesh(5, {}), 4, x, faces);
  EXPECT_NE(check.problem.find("5 vertices, the body has 4"), std::string::npos);
  check = read_body_mesh(body_mesh(4, {0, 2, 1, 0, 3, 2}), 4, x, faces);
  EXPECT_NE(check.problem.find("topology must stay fixed"), std::string::npos);
  auto nan = body_mesh(4, {});
  nan.vertices[2].y = std::nan("");
  check = read_body_mesh(nan, 4, x, faces);
  EXPECT_NE(check.problem.find("vertex 2 is not finite"), std::string::npos);
  EXPECT_EQ(x, before);
}

// Found by fuzz_body_input: without an expected vertex count, a message reusing the topology
// with fewer vertices than it references was accepted (indices past the end of the positions).
TEST(ReadBodyMesh, TooFewVerticesForTheTopologyIsUnusable) {
  Points x;
  Triangles faces;
  ASSERT_TRUE(read_body_mesh(body_mesh(4, {0, 1, 2, 0, 2, 3}), 0, x, faces).usable);
  const Points before = x;
  const auto check = read_body_mesh(body_mesh(3, {}), 0, x, faces);
  EXPECT_FALSE(check.usable);
  EXPECT_NE(check.problem.find("3 vertices, but the body's triangles use vertex 3"),
            std::string::npos)
      << check.problem;
  EXPECT_EQ(x, before);
  EXPECT_EQ(faces.rows(), 2);
}

TriMesh square() {
  TriMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  return m;
}

TEST(MsgConversions, GarmentMeshCarriesEveryVertex) {
  const TriMesh m = square();
  const Points n = vertex_normals(m.vertices, m.faces);
  Points v = Points::Constant(4, 3, 0.5);
  GarmentMesh msg;
  fill_garment_mesh(ros::Time(12.5), "world", "sheet", m.vertices, n, v, m.faces, msg);
  EXPECT_EQ(msg.header.stamp, ros::Time(12.5));
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_EQ(msg.garment_name, "sheet");
  ASSERT_EQ(msg.vertices.size(), 4u);
  EXPECT_DOUBLE_EQ(msg.vertices[2].y, 1.0);
  EXPECT_DOUBLE_EQ(msg.normals[0].z, 1.0);
  EXPECT_DOUBLE_EQ(msg.velocities[3].x, 0.5);
  EXPECT_EQ(msg.triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_THROW(fill_garment_mesh(ros::Time(1), "w", "g", m.vertices, n.topRows(2), v, m.faces, msg),
               Error);
}

TEST(MsgConversions, StrainColoursTheMarker) {
  const TriMesh rest = square();
  const MeshTopology topology = build_topology(rest);
  Points x = rest.vertices;
  x(1, 0) = 1.2;  // edges at vertex 1 stretched: 0-1 by 20 %
  Eigen::VectorXd strain;
  vertex_strain(topology, rest.vertices, x, strain);
  ASSERT_EQ(strain.size(), 4);
  EXPECT_NEAR(strain[1], 0.2, 1e-12);
  EXPECT_NEAR(strain[0], 0.2, 1e-12);
  EXPECT_LT(strain[3], 0.2);

  const auto cold = strain_color(0.0, 0.1), hot = strain_color(0.1, 0.1);
  EXPECT_GT(cold.b, cold.r);
  EXPECT_GT(hot.r, hot.b);
  EXPECT_EQ(strain_color(5.0, 0.1).r, hot.r);  // clamped
  EXPECT_EQ(strain_color(std::nan(""), 0.1).r, hot.r);

  visualization_msgs::Marker marker;
  fill_strain_marker(ros::Time(3), "world", "sheet", x, rest.faces, strain, 0.1, marker);
  EXPECT_EQ(marker.type, visualization_msgs::Marker::TRIANGLE_LIST);
  EXPECT_EQ(marker.ns, "sheet");
  ASSERT_EQ(marker.points.size(), 6u);
  ASSERT_EQ(marker.colors.size(), 6u);
  EXPECT_DOUBLE_EQ(marker.points[1].x, 1.2);  // face 0, corner 1 = vertex 1
  EXPECT_EQ(marker.colors[1].r, strain_color(strain[1], 0.1).r);
  EXPECT_DOUBLE_EQ(marker.pose.orientation.w, 1.0);
}

TEST(MsgConversions, PointCloudHasPositionsAndNormals) {
  const TriMesh m = square();
  const Points n = vertex_normals(m.vertices, m.faces);
  sensor_msgs::PointCloud2 cloud;
  fill_point_cloud(ros::Time(4), "world", m.vertices, n, cloud);
  EXPECT_EQ(cloud.width, 4u);
  EXPECT_EQ(cloud.height, 1u);
  EXPECT_TRUE(cloud.is_dense);
  ASSERT_EQ(cloud.fields.size(), 6u);
  sensor_msgs::PointCloud2ConstIterator<float> p(cloud, "x"), nz(cloud, "normal_z");
  for (int i = 0; i < 4; ++i, ++p, ++nz) {
    EXPECT_FLOAT_EQ(p[0], static_cast<float>(m.vertices(i, 0)));
    EXPECT_FLOAT_EQ(p[1], static_cast<float>(m.vertices(i, 1)));
    EXPECT_FLOAT_EQ(*nz, 1.0f);
  }
}

// A scene on disk: a 3 x 3 grid garment pinned to the arm link and to an external frame.
struct SceneFiles {
  TempDir dir;
  SceneConfig config;
  int corner = -1, far_corner = -1;  // vertex indices (as load_mesh orders them)
  SceneFiles() {
    TriMesh grid;
    grid.vertices.resize(9, 3);
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) grid.vertices.row(3 * j + i) << 0.2 + 0.1 * i, 0.0, 0.1 - 0.1 * j;
    }
    grid.faces.resize(8, 3);
    int f = 0;
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i, f += 2) {
        const int a = 3 * j + i;
        grid.faces.row(f) << a, a + 1, a + 4;
        grid.faces.row(f + 1) << a, a + 4, a + 3;
      }
    }
    save_mesh(grid, dir.file("grid.obj"));
    const TriMesh loaded = load_mesh(dir.file("grid.obj"));
    for (int v = 0; v < loaded.num_vertices(); ++v) {
      // assimp reorders vertices (and stores floats): find the corners by position.
      if ((loaded.vertices.row(v) - grid.vertices.row(0)).norm() < 1e-6) corner = v;
      if ((loaded.vertices.row(v) - grid.vertices.row(2)).norm() < 1e-6) far_corner = v;
    }
    dir.write("two.urdf", kUrdf);
    dir.write("scene.yaml", fmt::format(R"(name: edit
body: {{type: urdf, urdf: two.urdf, root_frame: base, rest_root: {{xyz: [0, 0, 0.5]}}}}
frames: [{{name: hand, rest_pose: {{xyz: [1, 0, 1]}}}}]
garments:
  - name: flag
    mesh: grid.obj
    pins:
      - {{name: top, frame: arm, vertices: [{}]}}
      - {{name: held, frame: hand, vertices: [{}]}}
)",
                                        corner, far_corner));
    config = SceneConfig::load(dir.file("scene.yaml"));
  }
};

TEST(SceneEdit, ABodyGivenAtRunTimeBuildsTheSameModel) {
  const SceneFiles files;
  ASSERT_GE(files.corner, 0);
  const SceneModel from_file = SceneModel::build(files.config);
  const SceneModel given = build_scene_model(
      files.config, BodyModel::from_urdf_string(kUrdf, files.dir.path().string(), "xml"));
  EXPECT_EQ(given.frame_names, from_file.frame_names);
  EXPECT_EQ(given.num_body_links, from_file.num_body_links);
  EXPECT_EQ(given.body_faces, from_file.body_faces);
  EXPECT_TRUE(given.body_rest.isApprox(from_file.body_rest, 1e-12));
  ASSERT_TRUE(given.body.has_value());
  EXPECT_EQ(given.config.body.type, "urdf");
  EXPECT_EQ(given.config.frames.size(), 1u);
  ASSERT_EQ(given.garments.size(), 1u);
  ASSERT_EQ(given.garments[0].pins.size(), 2u);
  for (size_t p = 0; p < 2; ++p) {
    EXPECT_EQ(given.garments[0].pins[p].frame, from_file.garments[0].pins[p].frame);
    EXPECT_TRUE(
        given.garments[0].pins[p].local.isApprox(from_file.garments[0].pins[p].local, 1e-12));
  }
  EXPECT_EQ(given.garments[0].cloth.pinned, from_file.garments[0].cloth.pinned);

  SceneConfig clash = files.config;
  clash.frames[0].name = "arm";
  EXPECT_THROW(build_scene_model(clash, BodyModel::from_urdf_string(kUrdf, "", "xml")), SceneError);
}

TEST(SceneEdit, AttachDetachAndMaterial) {
  const SceneFiles files;
  SceneModel model = SceneModel::build(files.config);
  const int g = garment_index(model, "flag");
  ASSERT_EQ(g, 0);
  EXPECT_EQ(garment_index(model, "cape"), -1);

  const int gripper = add_external_frame(model, "gripper", Isometry::Identity());
  EXPECT_EQ(gripper, static_cast<int>(model.frame_names.size()) - 1);
  EXPECT_EQ(add_external_frame(model, "gripper", Isometry::Identity()), gripper);
  EXPECT_EQ(model.config.frames.back().name, "gripper");

  PinSet pin;
  pin.name = "grab";
  pin.frame = gripper;
  pin.vertices = {4};
  pin.local = Points::Zero(1, 3);
  attach_pin_set(model, g, pin);
  EXPECT_EQ(model.garments[0].pins.size(), 3u);
  EXPECT_TRUE(model.garments[0].cloth.is_pinned(4));
  EXPECT_EQ(model.config.garments[0].pins.back().frame, "gripper");

  const ClothModel before = model.garments[0].cloth;
  pin.vertices = {99};
  pin.name = "bad";
  EXPECT_THROW(attach_pin_set(model, g, pin), Error);
  pin.vertices = {5};
  pin.name = "grab";
  EXPECT_THROW(attach_pin_set(model, g, pin), Error);  // duplicate name
  pin.name = "mismatch";
  pin.local = Points::Zero(2, 3);
  EXPECT_THROW(attach_pin_set(model, g, pin), Error);
  EXPECT_EQ(model.garments[0].pins.size(), 3u);
  EXPECT_EQ(model.garments[0].cloth.pinned, before.pinned);

  detach_pin_set(model, g, "top");
  EXPECT_FALSE(model.garments[0].cloth.is_pinned(files.corner));
  EXPECT_TRUE(model.garments[0].cloth.is_pinned(4));
  EXPECT_EQ(model.config.garments[0].pins.size(), 2u);
  try {
    detach_pin_set(model, g, "top");
    ADD_FAILURE() << "detached twice";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no pin set 'top' (it has: held, grab)"),
              std::string::npos)
        << e.what();
  }

  Material heavy = model.garments[0].cloth.material;
  heavy.area_density *= 2;
  const double mass = model.garments[0].cloth.mass.sum();
  set_garment_material(model, g, heavy);
  EXPECT_NEAR(model.garments[0].cloth.mass.sum(), 2 * mass, 1e-12);
  EXPECT_DOUBLE_EQ(model.config.garments[0].material.area_density, heavy.area_density);
  Material bad = heavy;
  bad.mu = -1;
  EXPECT_THROW(set_garment_material(model, g, bad), PhysicsError);
  EXPECT_NEAR(model.garments[0].cloth.mass.sum(), 2 * mass, 1e-12);
  EXPECT_TRUE(model.garments[0].cloth.is_pinned(4));  // pins survive a material change
  EXPECT_THROW(set_garment_material(model, 3, heavy), Error);
}

TEST(SceneEdit, BodyMeshForABodylessScene) {
  SceneModel model;
  const TriMesh m = square();
  set_body_mesh(model, m.faces, m.vertices);
  EXPECT_EQ(model.body_faces.rows(), 2);
  Triangles bad = m.faces;
  bad(0, 0) = 9;
  EXPECT_THROW(set_body_mesh(model, bad, m.vertices), Error);
  EXPECT_THROW(set_body_mesh(model, Triangles(), m.vertices), Error);
}

}  // namespace
}  // namespace hood_cloth
