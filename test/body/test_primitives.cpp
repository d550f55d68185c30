#include <gtest/gtest.h>

#include <cmath>

#include "body_test_util.h"
#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

using test::closed_and_oriented;
using test::signed_volume;

TEST(Primitives, BoxIsClosedOutwardWithExactVolumeAndExtents) {
  const TriMesh box = make_box(Vec3(0.2, 0.4, 1.0));
  EXPECT_EQ(box.num_vertices(), 8);
  EXPECT_EQ(box.num_faces(), 12);
  EXPECT_TRUE(closed_and_oriented(box.faces));
  EXPECT_NEAR(signed_volume(box.vertices, box.faces), 0.2 * 0.4 * 1.0, 1e-12);
  EXPECT_TRUE(box.vertices.colwise().maxCoeff().isApprox(Eigen::RowVector3d(0.1, 0.2, 0.5)));
  EXPECT_TRUE(box.vertices.colwise().minCoeff().isApprox(Eigen::RowVector3d(-0.1, -0.2, -0.5)));
}

TEST(Primitives, BoxFaceNormalsPointAwayFromTheCentre) {
  const TriMesh box = make_box(Vec3(1, 2, 3));
  for (int f = 0; f < box.num_faces(); ++f) {
    const Vec3 a = box.vertices.row(box.faces(f, 0)), b = box.vertices.row(box.faces(f, 1)),
               c = box.vertices.row(box.faces(f, 2));
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3.0), 0) << "triangle " << f;
  }
}

TEST(Primitives, CylinderIsClosedAlongZWithThePolygonPrismVolume) {
  const double r = 0.05, length = 0.3;
  for (int n : {3, 8, 24}) {
    const TriMesh cyl = make_cylinder(r, length, n);
    EXPECT_EQ(cyl.num_faces(), 4 * n);
    EXPECT_TRUE(closed_and_oriented(cyl.faces)) << n << " segments";
    // The inscribed regular n-gon prism: area n/2 r^2 sin(2 pi / n).
    const double prism = 0.5 * n * r * r * std::sin(2 * EIGEN_PI / n) * length;
    EXPECT_NEAR(signed_volume(cyl.vertices, cyl.faces), prism, 1e-12) << n << " segments";
    EXPECT_NEAR(cyl.vertices.col(2).maxCoeff(), length / 2, 1e-15);
    EXPECT_NEAR(cyl.vertices.col(2).minCoeff(), -length / 2, 1e-15);
  }
  const TriMesh fine = make_cylinder(r, length, 64);
  EXPECT_NEAR(signed_volume(fine.vertices, fine.faces), EIGEN_PI * r * r * length,
              0.01 * EIGEN_PI * r * r * length);
}

TEST(Primitives, SphereIsClosedOnTheSurfaceAndConvergesToTheBallVolume) {
  const double r = 0.1;
  const double ball = 4.0 / 3.0 * EIGEN_PI * r * r * r;
  double previous_error = 1;
  for (int n : {3, 4, 12, 24, 48}) {
    const TriMesh s = make_sphere(r, n);
    EXPECT_TRUE(closed_and_oriented(s.faces)) << n << " segments";
    EXPECT_TRUE(s.vertices.rowwise().norm().isApproxToConstant(r, 1e-12)) << n << " segments";
    const double volume = signed_volume(s.vertices, s.faces);
    EXPECT_GT(volume, 0) << n << " segments";
    EXPECT_LT(volume, ball) << "inscribed polyhedron, " << n << " segments";
    const double error = (ball - volume) / ball;
    EXPECT_LT(error, previous_error) << n << " segments";
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.01);  // 48 segments
  const TriMesh s24 = make_sphere(r, 24);
  EXPECT_LT((ball - signed_volume(s24.vertices, s24.faces)) / ball, 0.05);
}

TEST(Primitives, RejectBadSizes) {
  EXPECT_THROW(make_box(Vec3(1, 0, 1)), Error);
  EXPECT_THROW(make_box(Vec3(1, NAN, 1)), Error);
  EXPECT_THROW(make_cylinder(-1, 1, 8), Error);
  EXPECT_THROW(make_cylinder(1, 1, 2), Error);
  EXPECT_THROW(make_sphere(INFINITY, 8), Error);
  try {
    make_sphere(0.1, 2);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("segments"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hood_cloth
