// The default garments: mesh validity and quality, pins, materials, clearance from the posed
// body, and the files (OBJ round trip, garment YAML read by SceneConfig).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "assets_test_util.h"
#include "hood_cloth/assets/default_scene.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth::assets {
namespace {

const std::vector<GarmentAsset>& garments() {
  static const std::vector<GarmentAsset> g = make_default_garments();
  return g;
}

const GarmentAsset& garment(const std::string& name) {
  for (const auto& g : garments()) {
    if (g.name == name) return g;
  }
  throw std::runtime_error("no garment " + name);
}

Vec3 vertex(const TriMesh& m, int v) { return m.vertices.row(v).transpose(); }

TEST(DefaultGarments, NamesSizesAndValidMeshes) {
  ASSERT_EQ(garments().size(), 4u);
  const std::vector<std::string> names = {"skirt", "tube_top", "cape", "towel"};
  // Euler characteristic: a tube (two boundary loops) 0, a sheet 1.
  const std::map<std::string, int> euler = {
      {"skirt", 0}, {"tube_top", 0}, {"cape", 1}, {"towel", 1}};
  for (size_t i = 0; i < names.size(); ++i) {
    const GarmentAsset& g = garments()[i];
    EXPECT_EQ(g.name, names[i]);
    EXPECT_FALSE(g.description.empty());
    EXPECT_GE(g.rest.num_vertices(), 1000) << g.name;
    EXPECT_LE(g.rest.num_vertices(), 5000) << g.name;
    TriMesh copy = g.rest;
    MeshValidationOptions strict;
    strict.remove_degenerate = strict.remove_unreferenced = strict.fix_orientation = false;
    const MeshRepairReport report = validate_mesh(copy, g.name, strict);
    EXPECT_EQ(report.connected_components, 1) << g.name;
    const MeshTopology topo = build_topology(g.rest);
    EXPECT_EQ(g.rest.num_vertices() - static_cast<int>(topo.edges.size()) + g.rest.num_faces(),
              euler.at(g.name))
        << g.name;
  }
}

// Angles and edge lengths of every triangle.
struct Quality {
  double min_angle = 180, mean_min_angle = 0, edge_ratio = 0;  // degrees; longest / shortest
};
Quality quality(const TriMesh& m) {
  Quality q;
  double shortest = 1e9, longest = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    double face_min = 180;
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = vertex(m, m.faces(f, k)), b = vertex(m, m.faces(f, (k + 1) % 3)),
                 c = vertex(m, m.faces(f, (k + 2) % 3));
      face_min = std::min(face_min,
                          std::acos((b - a).normalized().dot((c - a).normalized())) * 180 / M_PI);
      shortest = std::min(shortest, (b - a).norm());
      longest = std::max(longest, (b - a).norm());
    }
    q.min_angle = std::min(q.min_angle, face_min);
    q.mean_min_angle += face_min / m.num_faces();
  }
  q.edge_ratio = longest / shortest;
  return q;
}

TEST(DefaultGarments, NearEquilateralTriangles) {
  for (const auto& g : garments()) {
    const Quality q = quality(g.rest);
    // Staggered rows: interior triangles near 60 degrees. Tubes lose a little where a ring
    // gains a vertex; sheets have half triangles at their side edges (30-60-90, sheared to
    // about 27 degrees where the cape widens fast below the shoulders).
    const bool sheet = g.name == "cape" || g.name == "towel";
    EXPECT_GT(q.min_angle, sheet ? 25.0 : 35.0) << g.name;
    EXPECT_GT(q.mean_min_angle, 50.0) << g.name;
    EXPECT_LT(q.edge_ratio, 4.0) << g.name;
  }
}

TEST(DefaultGarments, NormalsFaceAwayFromTheBody) {
  for (const auto& g : garments()) {
    int away = 0;
    for (int f = 0; f < g.rest.num_faces(); ++f) {
      const Vec3 a = vertex(g.rest, g.rest.faces(f, 0)), b = vertex(g.rest, g.rest.faces(f, 1)),
                 c = vertex(g.rest, g.rest.faces(f, 2));
      const Vec3 n = (b - a).cross(c - a);
      Vec3 out = (a + b + c) / 3;  // from the body's vertical axis outwards
      out.z() = 0;
      if (g.name == "towel") out = Vec3::UnitX();
      away += n.dot(out) > 0 ? 1 : 0;
    }
    EXPECT_EQ(away, g.rest.num_faces()) << g.name;
  }
}

TEST(DefaultGarments, PinsAndMaterials) {
  const Mannequin m = make_mannequin();
  const std::map<std::string, std::vector<std::pair<std::string, std::string>>> expected = {
      {"skirt", {{"waistband", "pelvis"}}},
      {"tube_top", {{"top_hem", "chest"}}},
      {"cape", {{"shoulders", "chest"}}},
      {"towel", {{"left_corner", kGripperLeft}, {"right_corner", kGripperRight}}}};
  const MaterialRange range;
  for (const auto& g : garments()) {
    const auto& want = expected.at(g.name);
    ASSERT_EQ(g.pins.size(), want.size()) << g.name;
    std::set<int> all;
    for (size_t i = 0; i < want.size(); ++i) {
      const PinSet& pin = g.pins[i];
      EXPECT_EQ(pin.name, want[i].first);
      EXPECT_EQ(pin.frame, want[i].second);
      ASSERT_FALSE(pin.vertices.empty()) << pin.name;
      EXPECT_TRUE(std::is_sorted(pin.vertices.begin(), pin.vertices.end()));
      for (int v : pin.vertices) {
        EXPECT_GE(v, 0);
        EXPECT_LT(v, g.rest.num_vertices());
        EXPECT_TRUE(all.insert(v).second) << g.name << ": vertex " << v << " pinned twice";
      }
      if (g.name != "towel") {
        EXPECT_GE(m.link_index(pin.frame), 0) << pin.frame;
      }
    }
    // Body garments: the pinned row is the garment's top edge, all at one height.
    if (g.name != "towel") {
      const double top = g.rest.vertices.col(2).maxCoeff();
      for (int v : g.pins[0].vertices) EXPECT_NEAR(vertex(g.rest, v).z(), top, 1e-9) << g.name;
      int on_top = 0;
      for (int v = 0; v < g.rest.num_vertices(); ++v) on_top += vertex(g.rest, v).z() > top - 1e-9;
      EXPECT_EQ(on_top, static_cast<int>(g.pins[0].vertices.size())) << g.name;
    }
    const Material& mat = g.material;
    EXPECT_GE(mat.area_density, range.area_density_min) << g.name;
    EXPECT_LE(mat.area_density, range.area_density_max) << g.name;
    EXPECT_GE(mat.mu, range.mu_min) << g.name;
    EXPECT_LE(mat.mu, range.mu_max) << g.name;
    EXPECT_GE(mat.lambda, range.lambda_min) << g.name;
    EXPECT_LE(mat.lambda, range.lambda_max) << g.name;
    EXPECT_GE(mat.bending, range.bending_min) << g.name;
    EXPECT_LE(mat.bending, range.bending_max) << g.name;
  }
  // The towel's corners: a few vertices at each gripper, the corner itself among them.
  const GarmentAsset& towel = garment("towel");
  const auto grippers = gripper_rest_poses();
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_GE(towel.pins[c].vertices.size(), 6u);
    EXPECT_LE(towel.pins[c].vertices.size(), 10u);
    double nearest = 1;
    for (int v : towel.pins[c].vertices) {
      const double d = (vertex(towel.rest, v) - grippers[c].second.translation()).norm();
      EXPECT_LT(d, 0.035);
      nearest = std::min(nearest, d);
    }
    EXPECT_LT(nearest, 1e-12);
  }
  const Vec3 extent =
      towel.rest.vertices.colwise().maxCoeff() - towel.rest.vertices.colwise().minCoeff();
  EXPECT_NEAR(extent.x(), 0.0, 1e-12);
  EXPECT_NEAR(extent.y(), 0.5, 1e-12);
  EXPECT_NEAR(extent.z(), 0.5, 1e-12);
}

// Sample points of a garment: vertices, edge midpoints and face centroids.
std::vector<Vec3> samples(const TriMesh& m) {
  std::vector<Vec3> out;
  for (int v = 0; v < m.num_vertices(); ++v) out.push_back(vertex(m, v));
  for (int f = 0; f < m.num_faces(); ++f) {
    const Vec3 a = vertex(m, m.faces(f, 0)), b = vertex(m, m.faces(f, 1)),
               c = vertex(m, m.faces(f, 2));
    out.push_back((a + b + c) / 3);
    out.push_back((a + b) / 2);
  }
  return out;
}

TEST(DefaultGarments, ClearOfThePosedBodyAtRest) {
  const Mannequin m = make_mannequin();
  const BodyModel& body = test::mannequin_body();
  const test::BodyDistance distance(
      body, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size())), m.rest_root);
  for (const auto& g : garments()) {
    const bool towel = g.name == "towel";
    double closest = 1.0;
    std::string where;
    // Searching only as far as the bound to check keeps the queries fast.
    const double reach = towel ? 0.35 : 0.05;
    for (const Vec3& p : samples(g.rest)) {
      std::string link;
      const double d = distance(p, reach, &link);
      if (d < closest) {
        closest = d;
        where = link;
      }
    }
    // Outside the body by more than the collision margin (2 mm) everywhere; the towel hangs
    // well away from it.
    EXPECT_GT(closest, towel ? 0.3 : 0.004) << g.name << " nearest to " << where;
    if (towel) continue;
    // Fitted where pinned: the pinned row within a few cm of the body.
    double farthest_pin = 0;
    for (int v : g.pins[0].vertices) {
      farthest_pin = std::max(farthest_pin, distance(vertex(g.rest, v), 0.05));
    }
    EXPECT_LT(farthest_pin, 0.035) << g.name;
  }
}

TEST(DefaultGarments, PinnedVerticesStayOutsideTheBodyInEveryMotion) {
  // Pinned vertices are prescribed: if the body swallowed one, no solver could resolve it.
  const Mannequin m = make_mannequin();
  const BodyModel& body = test::mannequin_body();
  const Eigen::VectorXd rest_q =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size()));
  const auto rest_frames = body.link_poses(rest_q, m.rest_root);
  for (const auto& mo : make_default_motions()) {
    Eigen::VectorXd q = rest_q;
    for (size_t i = 0; i < mo.times.size(); i += 6) {
      for (size_t j = 0; j < mo.joint_names.size(); ++j) {
        q[body.joint_index(mo.joint_names[j])] = mo.positions[i][static_cast<Eigen::Index>(j)];
      }
      const auto frames = body.link_poses(q, mo.root_poses[i]);
      const test::BodyDistance distance(body, q, mo.root_poses[i]);
      for (const auto& g : garments()) {
        for (const auto& pin : g.pins) {
          const int link = body.link_index(pin.frame);
          if (link < 0) continue;  // a gripper
          const Isometry follow =
              frames[static_cast<size_t>(link)] * rest_frames[static_cast<size_t>(link)].inverse();
          for (int v : pin.vertices) {
            std::string inside;
            const double d = distance(follow * vertex(g.rest, v), 0.05, &inside);
            ASSERT_GT(d, 0.0) << g.name << " " << pin.name << " vertex " << v << " is inside "
                              << inside << " in " << mo.name << " at " << mo.times[i] << " s";
          }
        }
      }
    }
  }
}

TEST(DefaultGarments, WriteGarmentRejectsBadInput) {
  test::TempDir dir;
  GarmentAsset g = garments()[0];
  g.pins[0].vertices.push_back(g.rest.num_vertices());
  try {
    write_garment(g, dir.path().string());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("skirt"), std::string::npos) << e.what();
  }
  g.name.clear();
  EXPECT_THROW(write_garment(g, dir.path().string()), Error);
  EXPECT_THROW(write_garment(garments()[0], "/proc/hood_cloth_not_writable"), Error);
  EXPECT_THROW(write_mannequin("/proc/hood_cloth_not_writable"), Error);
}

TEST(DefaultGarments, FilesRoundTripThroughLoadMeshAndSceneConfig) {
  test::TempDir dir;
  const auto garment_dir = dir.path() / "garments";
  for (const auto& g : garments()) write_garment(g, garment_dir.string());
  // A scene that takes every garment from its file.
  {
    std::ofstream scene(dir.path() / "scene.yaml");
    scene << "name: round_trip\nbody: {type: none}\ngarments:\n";
    for (const auto& g : garments()) scene << "  - file: garments/" << g.name << ".yaml\n";
  }
  const SceneConfig cfg = SceneConfig::load((dir.path() / "scene.yaml").string());
  ASSERT_EQ(cfg.garments.size(), garments().size());
  for (size_t i = 0; i < garments().size(); ++i) {
    const GarmentAsset& g = garments()[i];
    const GarmentConfig& c = cfg.garments[i];
    EXPECT_EQ(c.name, g.name);
    EXPECT_DOUBLE_EQ(c.material.area_density, g.material.area_density);
    EXPECT_DOUBLE_EQ(c.material.mu, g.material.mu);
    EXPECT_DOUBLE_EQ(c.material.lambda, g.material.lambda);
    EXPECT_DOUBLE_EQ(c.material.bending, g.material.bending);
    ASSERT_EQ(c.pins.size(), g.pins.size());
    for (size_t p = 0; p < g.pins.size(); ++p) {
      EXPECT_EQ(c.pins[p].name, g.pins[p].name);
      EXPECT_EQ(c.pins[p].frame, g.pins[p].frame);
      EXPECT_EQ(c.pins[p].vertices, g.pins[p].vertices);
    }
    // The loader's vertex order is the file's, so the pin indices hold.
    const TriMesh loaded = load_mesh(c.mesh);
    ASSERT_EQ(loaded.num_vertices(), g.rest.num_vertices()) << g.name;
    ASSERT_EQ(loaded.num_faces(), g.rest.num_faces()) << g.name;
    EXPECT_LT((loaded.vertices - g.rest.vertices).cwiseAbs().maxCoeff(), 1e-6) << g.name;
    EXPECT_EQ(loaded.faces, g.rest.faces) << g.name;
  }
}

}  // namespace
}  // namespace hood_cloth::assets
