// Capsule tessellation, mass properties, row stitching and ellipse arcs.
#include <gtest/gtest.h>

#include <cmath>

#include "hood_cloth/assets/shapes.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth::assets {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Every edge has two triangles, and validate_mesh finds nothing to repair.
void expect_closed_and_oriented(const TriMesh& mesh, const std::string& name) {
  TriMesh copy = mesh;
  MeshValidationOptions strict;
  strict.remove_degenerate = strict.remove_unreferenced = strict.fix_orientation = false;
  EXPECT_NO_THROW(validate_mesh(copy, name, strict)) << name;
  const MeshTopology topo = build_topology(mesh);
  for (const auto& e : topo.edges) ASSERT_TRUE(e.interior()) << name << ": open edge";
  EXPECT_EQ(topo.num_components, 1) << name;
  // Euler characteristic of a sphere.
  EXPECT_EQ(mesh.num_vertices() - static_cast<int>(topo.edges.size()) + mesh.num_faces(), 2)
      << name;
}

// Volume of the convex hull of two spheres (radius r0 at 0, r1 at L along z).
double tapered_capsule_volume(double r0, double r1, double L) {
  const double th = std::asin((r0 - r1) / L);
  const double z0 = r0 * std::sin(th), u1 = r1 * std::sin(th);
  const double bottom = kPi * (r0 * r0 * (z0 + r0) - (z0 * z0 * z0 + r0 * r0 * r0) / 3);
  const double p0 = r0 * std::cos(th), p1 = r1 * std::cos(th), h = L + u1 - z0;
  const double cone = kPi * h * (p0 * p0 + p0 * p1 + p1 * p1) / 3;
  const double top = kPi * (r1 * r1 * (r1 - u1) - (r1 * r1 * r1 - u1 * u1 * u1) / 3);
  return bottom + cone + top;
}

TEST(CapsuleShape, RadiusProfileIntegratesToTheHullVolume) {
  CapsuleShape s;
  s.length = 0.3;
  s.radius0 = 0.08;
  s.radius1 = 0.05;
  EXPECT_NEAR(s.radius_at(0.0), 0.08, 1e-3);        // near the equator of the bottom sphere
  EXPECT_NEAR(s.radius_at(0.3 + 0.05), 0.0, 1e-6);  // the top pole (rounding)
  EXPECT_EQ(s.radius_at(-0.1), 0.0);
  EXPECT_EQ(s.radius_at(0.36), 0.0);
  // Simpson's rule over the profile: pi rho(z)^2 dz.
  const int n = 20000;
  const double a = s.z_min(), b = s.z_max(), h = (b - a) / n;
  double sum = 0;
  for (int i = 0; i <= n; ++i) {
    const double r = s.radius_at(a + i * h);
    sum += (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2)) * kPi * r * r;
  }
  EXPECT_NEAR(sum * h / 3, tapered_capsule_volume(0.08, 0.05, 0.3), 1e-7);
}

TEST(CapsuleShape, RejectsInvalidShapes) {
  CapsuleShape s;
  s.length = 0.1;
  s.radius0 = 0.2;  // contains the other sphere
  s.radius1 = 0.05;
  EXPECT_THROW(s.validate("s"), Error);
  s.radius0 = 0.05;
  s.scale = Vec3(1, 0, 1);
  EXPECT_THROW(s.validate("s"), Error);
  s.scale = Vec3::Ones();
  EXPECT_NO_THROW(s.validate("s"));
  s.length = 0;  // a sphere needs equal radii
  s.radius1 = 0.06;
  EXPECT_THROW(s.validate("s"), Error);
  try {
    tessellate_capsule(s, 0.01, "my_link");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("my_link"), std::string::npos);
  }
  s.radius1 = 0.05;
  EXPECT_THROW(tessellate_capsule(s, 0.0, "s"), Error);
}

TEST(TessellateCapsule, SphereVerticesLieOnTheSurfaceAndMassMatches) {
  CapsuleShape s;
  s.radius0 = s.radius1 = 0.1;
  s.placement.translation() = Vec3(0.3, -0.2, 1.0);
  const TriMesh mesh = tessellate_capsule(s, 0.01, "sphere");
  expect_closed_and_oriented(mesh, "sphere");
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    EXPECT_NEAR((mesh.vertices.row(v).transpose() - Vec3(0.3, -0.2, 1.0)).norm(), 0.1, 1e-12);
  }
  const MassProperties mp = mass_properties(mesh, 1000.0, "sphere");
  const double volume = 4.0 / 3.0 * kPi * 1e-3;
  // An inscribed mesh of 1 cm edges loses well under 1% of the volume.
  EXPECT_LT(mp.volume, volume);
  EXPECT_GT(mp.volume, 0.99 * volume);
  EXPECT_NEAR(mp.mass, 1000.0 * mp.volume, 1e-12);
  EXPECT_LT((mp.com - Vec3(0.3, -0.2, 1.0)).norm(), 1e-4);
  const double i_sphere = 0.4 * mp.mass * 0.01;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.inertia(k, k), i_sphere, 0.02 * i_sphere);
  EXPECT_LT(std::abs(mp.inertia(0, 1)), 1e-3 * i_sphere);
}

TEST(TessellateCapsule, ScaledTaperedCapsuleIsClosedAndNearlyEquilateral) {
  CapsuleShape s;
  s.length = 0.3;
  s.radius0 = 0.08;
  s.radius1 = 0.05;
  s.scale = Vec3(0.7, 1.0, 0.8);
  s.placement.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const TriMesh mesh = tessellate_capsule(s, 0.015, "capsule");
  expect_closed_and_oriented(mesh, "capsule");
  const MassProperties mp = mass_properties(mesh, 1.0, "capsule");
  const double volume = tapered_capsule_volume(0.08, 0.05, 0.3) * 0.7 * 0.8;
  EXPECT_LT(mp.volume, volume);
  EXPECT_GT(mp.volume, 0.98 * volume);
  // Every vertex on the surface: back in the canonical frame its distance from the axis is
  // the profile radius (checked away from the poles, where the profile is steep).
  const Isometry inv = s.placement.inverse();
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3 c = (inv * Vec3(mesh.vertices.row(v).transpose())).cwiseQuotient(s.scale);
    if (c.z() < s.z_min() + 0.01 || c.z() > s.z_max() - 0.01) continue;
    EXPECT_NEAR(std::hypot(c.x(), c.y()), s.radius_at(c.z()), 1e-9);
  }
  // Triangle quality: no sliver anywhere, mostly near-equilateral.
  double min_angle = kPi;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = mesh.vertices.row(mesh.faces(f, k)).transpose();
      const Vec3 b = mesh.vertices.row(mesh.faces(f, (k + 1) % 3)).transpose();
      const Vec3 c = mesh.vertices.row(mesh.faces(f, (k + 2) % 3)).transpose();
      min_angle = std::min(min_angle, std::acos((b - a).normalized().dot((c - a).normalized())));
    }
  }
  EXPECT_GT(min_angle, 20.0 * kPi / 180.0);
}

// A box mesh built here, so the mass formulas are checked against exact values.
TriMesh box(const Vec3& lo, const Vec3& hi) {
  TriMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()),
        (i & 4 ? hi.z() : lo.z());
  }
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4,
      6, 1, 3, 5, 3, 7, 5;
  return m;
}

TEST(MassProperties, ExactForABox) {
  const Vec3 lo(0.5, -1.0, 2.0), size(0.1, 0.2, 0.3);
  const MassProperties mp = mass_properties(box(lo, lo + size), 800.0, "box");
  EXPECT_NEAR(mp.volume, 0.006, 1e-15);
  EXPECT_NEAR(mp.mass, 4.8, 1e-12);
  EXPECT_LT((mp.com - (lo + 0.5 * size)).norm(), 1e-12);
  const double m = 4.8;
  EXPECT_NEAR(mp.inertia(0, 0), m / 12 * (0.04 + 0.09), 1e-12);
  EXPECT_NEAR(mp.inertia(1, 1), m / 12 * (0.01 + 0.09), 1e-12);
  EXPECT_NEAR(mp.inertia(2, 2), m / 12 * (0.01 + 0.04), 1e-12);
  EXPECT_NEAR(mp.inertia(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(mp.inertia(1, 2), 0.0, 1e-12);
}

TEST(MassProperties, RejectsInwardMeshesAndBadDensity) {
  TriMesh m = box(Vec3::Zero(), Vec3::Ones());
  EXPECT_THROW(mass_properties(m, 0.0, "box"), Error);
  m.faces.col(1).swap(m.faces.col(2));
  EXPECT_THROW(mass_properties(m, 1.0, "box"), Error);
}

TEST(StitchRows, ClosedRowsMakeATubeOfStaggeredEquilateralTriangles) {
  const int n = 12;
  const double r = 1.0, edge = 2 * kPi * r / n, h = edge * std::sqrt(3.0) / 2;
  std::vector<std::vector<Vec3>> rows;
  for (int k = 0; k < 5; ++k) {
    std::vector<Vec3> row;
    for (int j = 0; j < n; ++j) {
      const double t = 2 * kPi * (j + 0.5 * (k % 2)) / n;
      row.emplace_back(r * std::cos(t), r * std::sin(t), k * h);
    }
    rows.push_back(row);
  }
  const TriMesh tube = stitch_rows(rows, true, "tube");
  EXPECT_EQ(tube.num_vertices(), 5 * n);
  EXPECT_EQ(tube.num_faces(), 4 * 2 * n);
  const MeshTopology topo = build_topology(tube);
  int boundary = 0;
  for (const auto& e : topo.edges) boundary += e.interior() ? 0 : 1;
  EXPECT_EQ(boundary, 2 * n);  // the two end rings
  // Rows upwards, counter-clockwise: normals point away from the axis.
  for (int f = 0; f < tube.num_faces(); ++f) {
    const Vec3 a = tube.vertices.row(tube.faces(f, 0)).transpose();
    const Vec3 b = tube.vertices.row(tube.faces(f, 1)).transpose();
    const Vec3 c = tube.vertices.row(tube.faces(f, 2)).transpose();
    Vec3 centroid = (a + b + c) / 3;
    centroid.z() = 0;
    EXPECT_GT((b - a).cross(c - a).dot(centroid), 0.0) << "face " << f;
  }
}

TEST(StitchRows, OpenRowsOfDifferentLengthsMakeASheet) {
  std::vector<std::vector<Vec3>> rows = {{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}},
                                         {{0, 0, -1}, {0.5, 0, -1}, {1.5, 0, -1}, {2, 0, -1}}};
  const TriMesh sheet = stitch_rows(rows, false, "sheet");
  EXPECT_EQ(sheet.num_faces(), 2 + 3);
  TriMesh copy = sheet;
  MeshValidationOptions strict;
  strict.remove_degenerate = strict.remove_unreferenced = strict.fix_orientation = false;
  EXPECT_NO_THROW(validate_mesh(copy, "sheet", strict));
  EXPECT_THROW(stitch_rows({rows[0]}, false, "one row"), Error);
  EXPECT_THROW(stitch_rows({rows[0], {{0, 0, 0}}}, false, "short row"), Error);
  EXPECT_THROW(stitch_rows({{{0, 0, 0}, {1, 0, 0}}, {{0, 0, 1}, {1, 0, 1}}}, true, "closed"),
               Error);
}

TEST(EllipseArc, EvenArcLength) {
  const EllipseArc circle(2.0, 2.0, 0.0, 2 * kPi);
  EXPECT_NEAR(circle.length(), 4 * kPi, 1e-5);
  EXPECT_NEAR(circle.parameter_at(kPi), kPi / 2, 1e-6);
  const EllipseArc e(0.3, 0.1, 0.5, 2.5);
  const int n = 10;
  for (int i = 0; i < n; ++i) {
    const double d = (e.point_at(e.length() * (i + 1) / n) - e.point_at(e.length() * i / n)).norm();
    EXPECT_NEAR(d, e.length() / n, 2e-3 * e.length() / n);
  }
  EXPECT_NEAR(e.parameter_at(-1.0), 0.5, 1e-12);
  EXPECT_NEAR(e.parameter_at(1e9), 2.5, 1e-12);
  EXPECT_THROW(EllipseArc(0.0, 1.0, 0.0, 1.0), Error);
  EXPECT_THROW(EllipseArc(1.0, 1.0, 1.0, 1.0), Error);
}

}  // namespace
}  // namespace hood_cloth::assets
