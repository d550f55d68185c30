// Small meshes and file helpers shared by the mesh tests.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../common/grid_mesh.h"
#include "../common/temp_dir.h"
#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth {
namespace test {

using hood_cloth::testing::TempDir;

/// A regular grid of nx x ny unit quads in the plane z = 0, each split along its (i,j)-(i+1,j+1)
/// diagonal, counter-clockwise seen from +z. Vertex (i, j) is j * (nx + 1) + i at (i, j, 0) * h.
inline TriMesh grid(int nx, int ny, double h = 1.0) {
  return testing::grid_mesh(nx + 1, ny + 1, h);
}

/// The unit square with corners 0 (0,0), 1 (1,0), 2 (1,1), 3 (0,1) at z = 0, as the triangles
/// (0,1,2) and (0,2,3), counter-clockwise seen from +z.
inline TriMesh square() {
  TriMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  return m;
}

/// The closed unit cube [0,1]^3, vertex x + 2y + 4z at (x, y, z), 12 triangles wound outwards.
inline TriMesh cube() {
  TriMesh m;
  m.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v) m.vertices.row(v) << (v & 1), ((v >> 1) & 1), ((v >> 2) & 1);
  m.faces.resize(12, 3);
  m.faces << 0, 2, 3, 0, 3, 1,  // z = 0
      4, 5, 7, 4, 7, 6,         // z = 1
      0, 1, 5, 0, 5, 4,         // y = 0
      2, 6, 7, 2, 7, 3,         // y = 1
      0, 4, 6, 0, 6, 2,         // x = 0
      1, 3, 7, 1, 7, 5;         // x = 1
  return m;
}

/// `a` and `b` as one mesh (b's indices shifted).
inline TriMesh concat(const TriMesh& a, const TriMesh& b) {
  TriMesh m;
  m.vertices.resize(a.num_vertices() + b.num_vertices(), 3);
  m.vertices << a.vertices, b.vertices;
  m.faces.resize(a.num_faces() + b.num_faces(), 3);
  m.faces << a.faces, (b.faces.array() + a.num_vertices()).matrix();
  return m;
}

/// Triangles as sets of corner positions, each rotated to start at its smallest corner so that
/// winding is kept and the starting corner does not matter.
inline std::vector<std::array<std::array<double, 3>, 3>> surface(const TriMesh& m) {
  std::vector<std::array<std::array<double, 3>, 3>> tris;
  for (int f = 0; f < m.num_faces(); ++f) {
    std::array<std::array<double, 3>, 3> t;
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) t[k][c] = m.vertices(m.faces(f, k), c);
    }
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    tris.push_back(t);
  }
  std::sort(tris.begin(), tris.end());
  return tris;
}

/// Expects `actual` to be `expected` up to vertex and triangle order (positions within `tol`).
inline void expect_same_surface(const TriMesh& actual, const TriMesh& expected, double tol = 1e-6) {
  ASSERT_EQ(actual.num_vertices(), expected.num_vertices());
  ASSERT_EQ(actual.num_faces(), expected.num_faces());
  // Snap actual positions to the expected ones, so float round-off does not reorder the sort.
  TriMesh snapped = actual;
  for (int v = 0; v < actual.num_vertices(); ++v) {
    int best = 0;
    for (int w = 1; w < expected.num_vertices(); ++w) {
      if ((expected.vertices.row(w) - actual.vertices.row(v)).norm() <
          (expected.vertices.row(best) - actual.vertices.row(v)).norm()) {
        best = w;
      }
    }
    ASSERT_LT((expected.vertices.row(best) - actual.vertices.row(v)).norm(), tol)
        << "vertex " << v << " of the loaded mesh matches no expected vertex";
    snapped.vertices.row(v) = expected.vertices.row(best);
  }
  EXPECT_EQ(surface(snapped), surface(expected));
}

/// Expects `fn` to throw MeshError whose message starts with `name` + ": " and contains every
/// string of `parts`.
template <typename Fn>
void expect_mesh_error(Fn&& fn, const std::string& name, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "no MeshError thrown";
  } catch (const MeshError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(name + ": ", 0), 0u)
        << "message does not start with '" << name << ": ': " << what;
    for (const std::string& p : parts) {
      EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
    }
  }
}

/// The mesh file `bytes` loaded by load_mesh_from_memory() with the format hint `hint`, as "mem".
inline TriMesh load_bytes(const std::string& bytes, const std::string& hint) {
  return load_mesh_from_memory(bytes.data(), bytes.size(), hint, "mem");
}

/// Expects load_bytes(bytes, hint) to throw MeshError naming "mem" with every string of `parts`.
inline void expect_bytes_error(const std::string& bytes, const std::string& hint,
                               const std::vector<std::string>& parts) {
  expect_mesh_error([&] { load_bytes(bytes, hint); }, "mem", parts);
}

/// The mesh file of the fuzz_mesh input `name` of fuzz/corpus/mesh/ (its first byte, the harness's
/// selector of hint and options, removed); "" when the input is missing (ADD_FAILURE).
inline std::string fuzz_mesh_input(const std::string& name) {
  std::ifstream in(std::string(HOOD_SOURCE_DIR) + "/fuzz/corpus/mesh/" + name, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) ADD_FAILURE() << "the regression input " << name << " is missing";
  return bytes.empty() ? bytes : bytes.substr(1);
}

}  // namespace test
}  // namespace hood_cloth
