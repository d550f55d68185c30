// TriangleBVH and PointGrid against brute force on random meshes, point sets and queries.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Exhaustive nearest face: the reference the tree must reproduce.
NearestFace brute_nearest(const Points& v, const Triangles& f, const Vec3& q) {
  NearestFace best;
  double best_d = kInf;
  for (int i = 0; i < f.rows(); ++i) {
    Vec3 bary;
    const Vec3 p =
        closest_point_on_triangle(q, v.row(f(i, 0)).transpose(), v.row(f(i, 1)).transpose(),
                                  v.row(f(i, 2)).transpose(), &bary);
    const double d = (p - q).norm();
    if (d < best_d) {
      best_d = d;
      best.face = i;
      best.point = p;
      best.barycentric = bary;
      best.distance = d;
    }
  }
  return best;
}

// Random triangle soup: vertices uniform in [-1, 1]^3, triangles of nearby random vertices.
TriMesh random_soup(std::mt19937& rng, int num_vertices, int num_faces) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<int> pick(0, num_vertices - 1);
  TriMesh m;
  m.vertices.resize(num_vertices, 3);
  for (int i = 0; i < num_vertices; ++i) m.vertices.row(i) << u(rng), u(rng), u(rng);
  m.faces.resize(num_faces, 3);
  for (int i = 0; i < num_faces; ++i) m.faces.row(i) << pick(rng), pick(rng), pick(rng);
  return m;
}

// Closed, outward-oriented UV sphere of radius r centred at the origin.
TriMesh uv_sphere(double r, int rings, int segments) {
  TriMesh m;
  const int n = 2 + (rings - 1) * segments;
  m.vertices.resize(n, 3);
  m.vertices.row(0) << 0, 0, r;
  m.vertices.row(n - 1) << 0, 0, -r;
  for (int i = 1; i < rings; ++i) {
    const double th = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * M_PI * j / segments;
      m.vertices.row(1 + (i - 1) * segments + j) << r * std::sin(th) * std::cos(ph),
          r * std::sin(th) * std::sin(ph), r * std::cos(th);
    }
  }
  std::vector<std::array<int, 3>> tris;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) {
    tris.push_back({0, ring(1, j), ring(1, j + 1)});
    tris.push_back({n - 1, ring(rings - 1, j + 1), ring(rings - 1, j)});
    for (int i = 1; i + 1 < rings; ++i) {
      tris.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      tris.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  m.faces.resize(static_cast<int>(tris.size()), 3);
  for (int i = 0; i < m.faces.rows(); ++i) m.faces.row(i) << tris[i][0], tris[i][1], tris[i][2];
  return m;
}

// Checks a tree answer against brute force: same distance, and a self-consistent result.
void expect_matches(const TriangleBVH& bvh, const TriMesh& m, const Vec3& q) {
  const NearestFace ref = brute_nearest(m.vertices, m.faces, q);
  const NearestFace got = bvh.nearest(q);
  ASSERT_GE(got.face, 0);
  EXPECT_NEAR(got.distance, ref.distance, 1e-12) << "query " << q.transpose();
  EXPECT_NEAR((got.point - q).norm(), got.distance, 1e-12);
  // The point is the barycentric combination of the reported face's vertices.
  Vec3 p = Vec3::Zero();
  for (int k = 0; k < 3; ++k)
    p += got.barycentric[k] * m.vertices.row(m.faces(got.face, k)).transpose();
  EXPECT_NEAR((p - got.point).norm(), 0, 1e-12);
  EXPECT_NEAR(got.barycentric.sum(), 1, 1e-12);
  EXPECT_GE(got.barycentric.minCoeff(), -1e-12);
}

TEST(ClosestPointOnTriangle, Regions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Vec3 bary;
  // Interior: projection onto the plane.
  EXPECT_TRUE(
      closest_point_on_triangle(Vec3(0.2, 0.3, 5), a, b, c, &bary).isApprox(Vec3(0.2, 0.3, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0.5, 0.2, 0.3)));
  // Vertex regions.
  EXPECT_TRUE(closest_point_on_triangle(Vec3(-1, -1, 1), a, b, c, &bary).isApprox(a));
  EXPECT_TRUE(bary.isApprox(Vec3(1, 0, 0)));
  EXPECT_TRUE(closest_point_on_triangle(Vec3(3, -1, 0), a, b, c, &bary).isApprox(b));
  EXPECT_TRUE(closest_point_on_triangle(Vec3(-1, 3, 0), a, b, c, &bary).isApprox(c));
  EXPECT_TRUE(bary.isApprox(Vec3(0, 0, 1)));
  // Edge regions.
  EXPECT_TRUE(
      closest_point_on_triangle(Vec3(0.25, -2, 0), a, b, c, &bary).isApprox(Vec3(0.25, 0, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0.75, 0.25, 0)));
  EXPECT_TRUE(closest_point_on_triangle(Vec3(1, 1, 0), a, b, c, &bary).isApprox(Vec3(0.5, 0.5, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0, 0.5, 0.5)));
  EXPECT_TRUE(
      closest_point_on_triangle(Vec3(-1, 0.5, 0), a, b, c, &bary).isApprox(Vec3(0, 0.5, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0.5, 0, 0.5)));
}

TEST(ClosestPointOnTriangle, DegenerateTriangles) {
  Vec3 bary;
  // Collinear: the nearest point of the segment from (0,0,0) to (2,0,0).
  const Vec3 p = closest_point_on_triangle(Vec3(1.5, 1, 0), Vec3(0, 0, 0), Vec3(1, 0, 0),
                                           Vec3(2, 0, 0), &bary);
  EXPECT_TRUE(p.isApprox(Vec3(1.5, 0, 0)));
  EXPECT_TRUE(p.allFinite() && bary.allFinite());
  // Two coincident vertices: a segment from a == b to c (the case Ericson's tests get wrong).
  const Vec3 q = closest_point_on_triangle(Vec3(0.5, 1, 1), Vec3(0, 0, 0), Vec3(0, 0, 0),
                                           Vec3(0, 0, 2), &bary);
  EXPECT_TRUE(q.isApprox(Vec3(0, 0, 1)));
  // All three coincident.
  const Vec3 r =
      closest_point_on_triangle(Vec3(1, 1, 1), Vec3(1, 2, 3), Vec3(1, 2, 3), Vec3(1, 2, 3), &bary);
  EXPECT_TRUE(r.isApprox(Vec3(1, 2, 3)));
  EXPECT_NEAR(bary.sum(), 1, 1e-15);
}

TEST(TriangleBVH, RandomSoupMatchesBruteForce) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int faces : {1, 3, 5, 17, 300, 2000}) {
    const TriMesh m = random_soup(rng, 200, faces);
    const TriangleBVH bvh(m.vertices, m.faces);
    EXPECT_EQ(bvh.num_faces(), faces);
    for (int i = 0; i < 200; ++i) expect_matches(bvh, m, Vec3(u(rng), u(rng), u(rng)));
    // Far away queries.
    for (int i = 0; i < 20; ++i) expect_matches(bvh, m, 100 * Vec3(u(rng), u(rng), u(rng)));
  }
}

TEST(TriangleBVH, QueriesOnTheSurfaceAndInsideAClosedMesh) {
  const TriMesh m = uv_sphere(0.3, 24, 32);
  const TriangleBVH bvh(m.vertices, m.faces);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> pick(0, m.num_faces() - 1);
  for (int i = 0; i < 300; ++i) {
    // A point on a random face: distance ~0, the point itself.
    const int f = pick(rng);
    double s = u(rng), t = u(rng);
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const Vec3 q = (1 - s - t) * m.vertices.row(m.faces(f, 0)).transpose() +
                   s * m.vertices.row(m.faces(f, 1)).transpose() +
                   t * m.vertices.row(m.faces(f, 2)).transpose();
    const NearestFace got = bvh.nearest(q);
    EXPECT_LT(got.distance, 1e-12);
    EXPECT_LT((got.point - q).norm(), 1e-12);
  }
  for (int i = 0; i < 300; ++i) {
    // Inside the sphere (including the centre region) and just outside.
    const Vec3 dir = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized();
    expect_matches(bvh, m, 0.3 * u(rng) * dir);
    const Vec3 outside = 0.31 * dir;
    expect_matches(bvh, m, outside);
    const NearestFace got = bvh.nearest(outside);
    EXPECT_GT(signed_plane_distance(m.vertices, m.faces, got.face, outside), 0);
    EXPECT_LT(signed_plane_distance(m.vertices, m.faces, got.face, 0.25 * dir), 0);
  }
  expect_matches(bvh, m, Vec3::Zero());
}

TEST(TriangleBVH, RefitOnMovedVertices) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  TriMesh m = uv_sphere(0.5, 16, 20);
  TriangleBVH bvh(m.vertices, m.faces);
  for (int round = 0; round < 3; ++round) {
    // Large random displacements: the boxes must follow, the topology stays.
    for (int i = 0; i < m.num_vertices(); ++i) {
      m.vertices.row(i) += 0.4 * Vec3(u(rng), u(rng), u(rng)).transpose();
    }
    bvh.refit(m.vertices);
    EXPECT_TRUE(bvh.vertices().isApprox(m.vertices));
    for (int i = 0; i < 200; ++i) expect_matches(bvh, m, Vec3(u(rng), u(rng), u(rng)));
  }
  Points wrong(m.num_vertices() + 1, 3);
  wrong.setZero();
  EXPECT_THROW(bvh.refit(wrong), Error);
}

TEST(TriangleBVH, MaxDistanceCutOff) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-2, 2);
  const TriMesh m = random_soup(rng, 100, 150);
  const TriangleBVH bvh(m.vertices, m.faces);
  for (int i = 0; i < 100; ++i) {
    const Vec3 q(u(rng), u(rng), u(rng));
    const NearestFace ref = brute_nearest(m.vertices, m.faces, q);
    EXPECT_EQ(bvh.nearest(q, ref.distance * (1 - 1e-9)).face, -1);
    const NearestFace got = bvh.nearest(q, ref.distance * (1 + 1e-9));
    ASSERT_GE(got.face, 0);
    EXPECT_NEAR(got.distance, ref.distance, 1e-12);
  }
  // Inclusive bound: a query exactly at distance 1 from a single triangle.
  Points v(3, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Triangles f(1, 3);
  f << 0, 1, 2;
  const TriangleBVH one(v, f);
  EXPECT_EQ(one.nearest(Vec3(0.25, 0.25, 1), 1.0).face, 0);
  EXPECT_EQ(one.nearest(Vec3(0.25, 0.25, 1), std::nextafter(1.0, 0.0)).face, -1);
  EXPECT_EQ(one.nearest(Vec3(0.25, 0.25, 0), 0.0).face, 0);
  EXPECT_THROW(one.nearest(Vec3(0, 0, 1), -1.0), Error);
  EXPECT_THROW(one.nearest(Vec3(0, 0, 1), std::nan("")), Error);
  EXPECT_THROW(one.nearest(Vec3(kInf, 0, 1)), Error);
}

TEST(TriangleBVH, NearestAllMatchesNearest) {
  const TriMesh m = uv_sphere(0.4, 10, 12);
  const TriangleBVH bvh(m.vertices, m.faces);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  Points q(50, 3);
  for (int i = 0; i < q.rows(); ++i) q.row(i) << u(rng), u(rng), u(rng);
  std::vector<NearestFace> out;
  bvh.nearest_all(q, 0.3, &out);
  ASSERT_EQ(out.size(), 50u);
  int found = 0;
  for (int i = 0; i < q.rows(); ++i) {
    const NearestFace one = bvh.nearest(q.row(i).transpose(), 0.3);
    EXPECT_EQ(out[i].face, one.face);
    EXPECT_EQ(out[i].distance, one.distance);
    found += one.face >= 0;
  }
  EXPECT_GT(found, 0);
  EXPECT_LT(found, 50);
}

TEST(TriangleBVH, EmptyMeshAndBadInput) {
  const TriangleBVH none;
  EXPECT_EQ(none.num_faces(), 0);
  EXPECT_EQ(none.nearest(Vec3(1, 2, 3)).face, -1);
  Points v(3, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  const TriangleBVH no_faces(v, Triangles(0, 3));
  EXPECT_EQ(no_faces.nearest(Vec3(0, 0, 0)).face, -1);
  Triangles bad(1, 3);
  bad << 0, 1, 3;
  EXPECT_THROW(TriangleBVH(v, bad), Error);
  bad << 0, -1, 2;
  EXPECT_THROW(TriangleBVH(v, bad), Error);
  Points nan_v = v;
  nan_v(1, 1) = std::nan("");
  Triangles f(1, 3);
  f << 0, 1, 2;
  EXPECT_THROW(TriangleBVH(nan_v, f), Error);
}

TEST(FaceNormal, OrientationAndSignedDistance) {
  Points v(3, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Triangles f(2, 3);
  f << 0, 1, 2, 0, 2, 1;
  EXPECT_TRUE(face_normal(v, f, 0).isApprox(Vec3(0, 0, 1)));
  EXPECT_TRUE(face_normal(v, f, 1).isApprox(Vec3(0, 0, -1)));
  EXPECT_DOUBLE_EQ(signed_plane_distance(v, f, 0, Vec3(5, 5, 0.25)), 0.25);
  EXPECT_DOUBLE_EQ(signed_plane_distance(v, f, 1, Vec3(5, 5, 0.25)), -0.25);
  const TriangleBVH bvh(v, f);
  EXPECT_TRUE(bvh.face_normal(1).isApprox(Vec3(0, 0, -1)));
  EXPECT_THROW(face_normal(v, f, 2), Error);
  EXPECT_THROW(signed_plane_distance(v, f, -1, Vec3::Zero()), Error);
  Points line(3, 3);
  line << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  EXPECT_EQ(face_normal(line, f, 0), Vec3::Zero());
}

int brute_nearest_point(const Points& p, const Vec3& q, double radius) {
  int best = -1;
  double best_d = kInf;
  for (int i = 0; i < p.rows(); ++i) {
    const double d = (p.row(i).transpose() - q).norm();
    if (d <= radius && d < best_d) best = i, best_d = d;
  }
  return best;
}

TEST(PointGrid, MatchesBruteForce) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int n : {1, 10, 1000, 5000}) {
    Points p(n, 3);
    for (int i = 0; i < n; ++i) p.row(i) << u(rng), u(rng), u(rng);
    for (double cell : {0.03, 0.1, 0.4}) {
      const PointGrid grid(p, cell);
      EXPECT_EQ(grid.num_points(), n);
      // Radii below, at and well above the cell size (several cells per axis).
      for (double radius : {0.0, 0.01, 0.03, 0.1, 0.35, 3.0}) {
        for (int i = 0; i < 100; ++i) {
          const Vec3 q(1.2 * u(rng), 1.2 * u(rng), 1.2 * u(rng));
          double d = -1;
          const int got = grid.nearest(q, radius, &d);
          ASSERT_EQ(got, brute_nearest_point(p, q, radius))
              << "n " << n << " cell " << cell << " radius " << radius;
          if (got >= 0) {
            EXPECT_DOUBLE_EQ(d, (p.row(got).transpose() - q).norm());
          }
        }
      }
    }
  }
}

TEST(PointGrid, RadiusBoundaryAndTies) {
  Points p(3, 3);
  p << 0.5, 0, 0, -0.5, 0, 0, 0, 0.75, 0;
  const PointGrid grid(p, 0.1);
  double d = 0;
  // Points 0 and 1 are exactly 0.5 away: inclusive radius, tie to the lower index.
  EXPECT_EQ(grid.nearest(Vec3::Zero(), 0.5, &d), 0);
  EXPECT_EQ(d, 0.5);
  EXPECT_EQ(grid.nearest(Vec3::Zero(), std::nextafter(0.5, 0.0)), -1);
  EXPECT_EQ(grid.nearest(Vec3(0, 0.75, 0), 0.0), 2);
  EXPECT_THROW(grid.nearest(Vec3::Zero(), -0.1), Error);
  EXPECT_THROW(grid.nearest(Vec3(std::nan(""), 0, 0), 0.1), Error);
}

TEST(PointGrid, UpdateMovedPoints) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Points p(500, 3);
  for (int i = 0; i < p.rows(); ++i) p.row(i) << u(rng), u(rng), u(rng);
  PointGrid grid(p, 0.03);
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < p.rows(); ++i) p.row(i) += Vec3(u(rng), u(rng), u(rng)).transpose();
    grid.update(p);
    for (int i = 0; i < 300; ++i) {
      const Vec3 q(2 * u(rng), 2 * u(rng), 2 * u(rng));
      ASSERT_EQ(grid.nearest(q, 0.05), brute_nearest_point(p, q, 0.05));
      ASSERT_EQ(grid.nearest(q, 0.2), brute_nearest_point(p, q, 0.2));
    }
  }
  EXPECT_THROW(grid.update(Points(3, 3)), Error);
}

TEST(PointGrid, EmptyAndBadInput) {
  const PointGrid none;
  EXPECT_EQ(none.nearest(Vec3::Zero(), 1.0), -1);
  const PointGrid empty(Points(0, 3), 0.03);
  EXPECT_EQ(empty.nearest(Vec3::Zero(), 1.0), -1);
  Points p(1, 3);
  p << 0, 0, 0;
  EXPECT_THROW(PointGrid(p, 0.0), Error);
  EXPECT_THROW(PointGrid(p, -1.0), Error);
  EXPECT_THROW(PointGrid(p, kInf), Error);
  p(0, 2) = kInf;
  EXPECT_THROW(PointGrid(p, 0.1), Error);
  // Very far points and queries still work (cell coordinates are clamped).
  Points far(2, 3);
  far << 1e300, 0, 0, -1e300, 0, 0;
  const PointGrid grid(far, 0.03);
  EXPECT_EQ(grid.nearest(Vec3(1e300, 0, 0), 1.0), 0);
  EXPECT_EQ(grid.nearest(Vec3(0, 0, 0), 1.0), -1);
}

}  // namespace
}  // namespace hood_cloth
