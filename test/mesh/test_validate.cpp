#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "mesh_test_util.h"

namespace hood_cloth {
namespace {

using test::concat;
using test::expect_mesh_error;
using test::grid;
using test::square;

bool same(const TriMesh& a, const TriMesh& b) {
  return a.vertices.rows() == b.vertices.rows() && a.faces.rows() == b.faces.rows() &&
         a.vertices == b.vertices && a.faces == b.faces;
}

/// Every interior edge is run in opposite directions by its two triangles.
bool consistently_oriented(const TriMesh& m) {
  const MeshTopology t = build_topology(m);
  for (const int e : t.interior_edges) {
    const MeshEdge& edge = t.edges[e];
    const auto forward = [&](int f) {
      for (int k = 0; k < 3; ++k) {
        if (m.faces(f, k) == edge.v0 && m.faces(f, (k + 1) % 3) == edge.v1) return true;
      }
      return false;
    };
    if (forward(edge.face0) == forward(edge.face1)) return false;
  }
  return true;
}

/// A strip of `n` quads around a circle; with `twist` its ends are glued after a half turn.
TriMesh strip(int n, bool twist) {
  TriMesh m;
  m.vertices.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double theta = 2 * M_PI * i / n;
    const double phi = twist ? theta / 2 : 0.0;  // the half turn of a Moebius strip
    for (int s = 0; s < 2; ++s) {
      const double w = s == 0 ? 0.2 : -0.2;
      const double r = 1.0 + w * std::cos(phi);
      m.vertices.row(2 * i + s) << r * std::cos(theta), r * std::sin(theta), w * std::sin(phi);
    }
  }
  m.faces.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const int t0 = 2 * i, b0 = 2 * i + 1;
    int t1 = 2 * ((i + 1) % n), b1 = t1 + 1;
    if (twist && i == n - 1) std::swap(t1, b1);  // top meets bottom across the seam
    m.faces.row(2 * i) << t0, b0, b1;
    m.faces.row(2 * i + 1) << t0, b1, t1;
  }
  return m;
}

TEST(ValidateMesh, ValidMeshIsLeftAlone) {
  TriMesh m = grid(3, 3, 0.1);
  const TriMesh before = m;
  const MeshRepairReport r = validate_mesh(m, "grid");
  EXPECT_TRUE(same(m, before));
  EXPECT_EQ(r.removed_unreferenced_vertices, 0);
  EXPECT_EQ(r.removed_degenerate_triangles, 0);
  EXPECT_EQ(r.flipped_triangles, 0);
  EXPECT_EQ(r.connected_components, 1);
}

TEST(ValidateMesh, SeveralComponentsAreValidAndOrientedIndependently) {
  TriMesh second = square();
  second.vertices.col(0).array() += 3.0;
  second.faces.col(1).swap(second.faces.col(2));  // wound the other way: still consistent
  TriMesh m = concat(concat(grid(2, 2), second), test::cube());
  const TriMesh before = m;
  const MeshRepairReport r = validate_mesh(m, "pieces");
  EXPECT_TRUE(same(m, before));
  EXPECT_EQ(r.flipped_triangles, 0);
  EXPECT_EQ(r.connected_components, 3);
}

TEST(ValidateMesh, FailsWithoutVertices) {
  TriMesh m;
  expect_mesh_error([&] { validate_mesh(m, "empty"); }, "empty", {"no vertices"});
}

TEST(ValidateMesh, FailsWithoutTriangles) {
  TriMesh m = square();
  m.faces.resize(0, 3);
  expect_mesh_error([&] { validate_mesh(m, "bare"); }, "bare", {"no triangles"});
}

TEST(ValidateMesh, FailsOnNaN) {
  TriMesh m = square();
  m.vertices(2, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_mesh_error([&] { validate_mesh(m, "nan.obj"); }, "nan.obj", {"vertex 2", "non-finite"});
}

TEST(ValidateMesh, FailsOnInfinity) {
  TriMesh m = square();
  m.vertices(3, 0) = -std::numeric_limits<double>::infinity();
  expect_mesh_error([&] { validate_mesh(m, "inf"); }, "inf", {"vertex 3", "non-finite"});
}

TEST(ValidateMesh, FailsOnIndexOutOfRange) {
  TriMesh m = square();
  m.faces(1, 2) = 4;
  expect_mesh_error([&] { validate_mesh(m, "idx"); }, "idx",
                    {"triangle 1", "vertex 4", "out of range [0, 4)"});
}

TEST(ValidateMesh, FailsOnNegativeIndex) {
  TriMesh m = square();
  m.faces(0, 0) = -1;
  expect_mesh_error([&] { validate_mesh(m, "neg"); }, "neg",
                    {"triangle 0", "vertex -1", "out of range"});
}

TEST(ValidateMesh, FailsOnRepeatedVertex) {
  TriMesh m = square();
  m.faces.row(1) << 0, 2, 2;
  expect_mesh_error([&] { validate_mesh(m, "rep"); }, "rep", {"triangle 1", "repeats vertex 2"});
}

/// The square plus a zero-area triangle (0, 1, 4) with vertex 4 on the edge 0-1.
TriMesh square_with_sliver() {
  TriMesh m = square();
  m.vertices.conservativeResize(5, 3);
  m.vertices.row(4) << 0.5, 0.0, 0.0;
  m.faces.conservativeResize(3, 3);
  m.faces.row(2) << 0, 4, 1;
  return m;
}

TEST(ValidateMesh, FailsOnZeroAreaWhenNotRemoving) {
  TriMesh m = square_with_sliver();
  MeshValidationOptions options;
  options.remove_degenerate = false;
  expect_mesh_error([&] { validate_mesh(m, "sliver", options); }, "sliver",
                    {"triangle 2", "zero area"});
}

TEST(ValidateMesh, RemovesZeroAreaTriangles) {
  TriMesh m = square_with_sliver();
  const MeshRepairReport r = validate_mesh(m, "sliver");
  EXPECT_EQ(r.removed_degenerate_triangles, 1);
  EXPECT_EQ(r.removed_unreferenced_vertices, 1);  // vertex 4 was only in the sliver
  EXPECT_TRUE(same(m, square()));
}

TEST(ValidateMesh, FailsWhenEveryTriangleHasZeroArea) {
  TriMesh m = square();
  m.vertices.col(1).setZero();  // all four corners on the x axis
  expect_mesh_error([&] { validate_mesh(m, "flat"); }, "flat", {"all 2 triangles", "zero area"});
}

TEST(ValidateMesh, FailsOnNonManifoldEdge) {
  TriMesh m = square();
  m.vertices.conservativeResize(5, 3);
  m.vertices.row(4) << 0.5, 0.5, 1.0;
  m.faces.conservativeResize(3, 3);
  m.faces.row(2) << 0, 2, 4;  // a fin on the diagonal
  expect_mesh_error([&] { validate_mesh(m, "fin"); }, "fin",
                    {"edge (0, 2)", "non-manifold", "3 triangles (0, 1, 2)"});
}

TEST(ValidateMesh, FailsOnDuplicateTriangle) {
  TriMesh m = square();
  m.faces.conservativeResize(3, 3);
  m.faces.row(2) << 2, 3, 0;  // triangle 1 again, rotated
  expect_mesh_error([&] { validate_mesh(m, "dup"); }, "dup", {"triangles 1 and 2", "duplicate"});
}

TEST(ValidateMesh, FailsOnReversedDuplicateTriangle) {
  TriMesh m = square();
  m.faces.conservativeResize(3, 3);
  m.faces.row(2) << 0, 2, 1;  // triangle 0, the other way round (a double-sided face)
  expect_mesh_error([&] { validate_mesh(m, "back"); }, "back", {"triangles 0 and 2", "duplicate"});
}

TEST(ValidateMesh, MessagesUseTheCallersTriangleNumbers) {
  // Triangle 0 is removed as degenerate; the duplicates are still named 2 and 3.
  TriMesh m = square_with_sliver();
  m.faces.conservativeResize(4, 3);
  m.faces << 0, 4, 1,  // the sliver
      0, 1, 2, 0, 2, 3, 0, 2, 3;
  expect_mesh_error([&] { validate_mesh(m, "renumbered"); }, "renumbered",
                    {"triangles 2 and 3", "duplicate"});
}

TEST(ValidateMesh, FailsOnUnreferencedVertexWhenNotRemoving) {
  TriMesh m = square();
  m.vertices.conservativeResize(5, 3);
  m.vertices.row(4) << 3, 3, 3;
  MeshValidationOptions options;
  options.remove_unreferenced = false;
  expect_mesh_error([&] { validate_mesh(m, "loose", options); }, "loose",
                    {"vertex 4", "referenced by no triangle"});
}

TEST(ValidateMesh, RemovesUnreferencedVerticesAndReindexes) {
  // Loose vertices at 0 and 3; the square's corners are 1, 2, 4, 5.
  TriMesh m;
  m.vertices.resize(6, 3);
  m.vertices << 9, 9, 9, 0, 0, 0, 1, 0, 0, 8, 8, 8, 1, 1, 0, 0, 1, 0;
  m.faces.resize(2, 3);
  m.faces << 1, 2, 4, 1, 4, 5;
  const MeshRepairReport r = validate_mesh(m, "loose");
  EXPECT_EQ(r.removed_unreferenced_vertices, 2);
  EXPECT_TRUE(same(m, square()));  // remaining vertices keep their order
}

TEST(ValidateMesh, FlipsTheMinorityToFixOrientation) {
  const TriMesh good = grid(3, 3);
  for (const int bad : {0, 7}) {  // the seed triangle of the search, and another
    TriMesh m = good;
    std::swap(m.faces(bad, 0), m.faces(bad, 1));
    ASSERT_FALSE(consistently_oriented(m));
    const MeshRepairReport r = validate_mesh(m, "flipped");
    EXPECT_EQ(r.flipped_triangles, 1) << bad;
    EXPECT_TRUE(consistently_oriented(m));
    // The majority wins: every normal is +z again.
    const Points n = vertex_normals(m.vertices, m.faces);
    for (int v = 0; v < n.rows(); ++v) EXPECT_GT(n(v, 2), 0.99) << bad << " vertex " << v;
  }
}

TEST(ValidateMesh, FailsOnInconsistentOrientationWhenNotFixing) {
  TriMesh m = square();
  m.faces.row(1) << 0, 3, 2;
  MeshValidationOptions options;
  options.fix_orientation = false;
  const TriMesh before = m;
  expect_mesh_error([&] { validate_mesh(m, "wound", options); }, "wound",
                    {"oriented inconsistently", "edge (0, 2)"});
  EXPECT_TRUE(same(m, before));
}

TEST(ValidateMesh, FailsOnMoebiusStrip) {
  TriMesh annulus = strip(8, false);
  EXPECT_EQ(validate_mesh(annulus, "annulus").flipped_triangles, 0);
  TriMesh moebius = strip(8, true);
  expect_mesh_error([&] { validate_mesh(moebius, "moebius"); }, "moebius", {"not orientable"});
}

TEST(ValidateMesh, LeavesMeshUnchangedOnFailure) {
  // Removable problems (a sliver, a loose vertex) followed by a fatal one (a duplicate).
  TriMesh m = square_with_sliver();
  m.vertices.conservativeResize(6, 3);
  m.vertices.row(5) << 4, 4, 4;
  m.faces.conservativeResize(4, 3);
  m.faces.row(3) << 0, 1, 2;
  const TriMesh before = m;
  EXPECT_THROW(validate_mesh(m, "mixed"), MeshError);
  EXPECT_TRUE(same(m, before));
}

TEST(ValidateMesh, FailsOnInvalidOption) {
  TriMesh m = square();
  MeshValidationOptions options;
  options.min_triangle_area = -1.0;
  expect_mesh_error([&] { validate_mesh(m, "opts", options); }, "opts", {"min_triangle_area"});
}

}  // namespace
}  // namespace hood_cloth
