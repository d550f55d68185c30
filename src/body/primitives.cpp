#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

void check_size(double value, const char* what) {
  if (!std::isfinite(value) || value <= 0) {
    throw Error(fmt::format("primitive {} must be finite and > 0, got {}", what, value));
  }
}

void check_segments(int segments) {
  if (segments < 3) throw Error(fmt::format("primitive needs >= 3 segments, got {}", segments));
}

// Appends the two triangles of quad (a, b, c, d), counter-clockwise seen from outside.
void add_quad(Triangles& f, int& row, int a, int b, int c, int d) {
  f.row(row++) << a, b, c;
  f.row(row++) << a, c, d;
}

}  // namespace

TriMesh make_box(const Vec3& size) {
  check_size(size.x(), "box size x");
  check_size(size.y(), "box size y");
  check_size(size.z(), "box size z");
  TriMesh m;
  m.vertices.resize(8, 3);
  // Vertex i has bit 0 -> +x, bit 1 -> +y, bit 2 -> +z.
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) = 0.5 * Vec3((i & 1) ? size.x() : -size.x(), (i & 2) ? size.y() : -size.y(),
                                   (i & 4) ? size.z() : -size.z());
  }
  m.faces.resize(12, 3);
  int row = 0;
  add_quad(m.faces, row, 0, 2, 3, 1);  // -z
  add_quad(m.faces, row, 4, 5, 7, 6);  // +z
  add_quad(m.faces, row, 0, 1, 5, 4);  // -y
  add_quad(m.faces, row, 2, 6, 7, 3);  // +y
  add_quad(m.faces, row, 0, 4, 6, 2);  // -x
  add_quad(m.faces, row, 1, 3, 7, 5);  // +x
  return m;
}

TriMesh make_cylinder(double radius, double length, int segments) {
  check_size(radius, "cylinder radius");
  check_size(length, "cylinder length");
  check_segments(segments);
  const int n = segments;
  TriMesh m;
  // Bottom ring [0, n), top ring [n, 2n), bottom centre 2n, top centre 2n + 1.
  m.vertices.resize(2 * n + 2, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * EIGEN_PI * i / n;
    const double x = radius * std::cos(a), y = radius * std::sin(a);
    m.vertices.row(i) << x, y, -0.5 * length;
    m.vertices.row(n + i) << x, y, 0.5 * length;
  }
  m.vertices.row(2 * n) << 0, 0, -0.5 * length;
  m.vertices.row(2 * n + 1) << 0, 0, 0.5 * length;
  m.faces.resize(4 * n, 3);
  int row = 0;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    add_quad(m.faces, row, i, j, n + j, n + i);
    m.faces.row(row++) << 2 * n + 1, n + i, n + j;
    m.faces.row(row++) << 2 * n, j, i;
  }
  return m;
}

TriMesh make_sphere(double radius, int segments) {
  check_size(radius, "sphere radius");
  check_segments(segments);
  const int n = segments;
  const int bands = std::max(2, segments / 2);
  const int rings = bands - 1;
  TriMesh m;
  // North pole 0, ring k (0-based, from the north) at 1 + k n, south pole last.
  m.vertices.resize(2 + rings * n, 3);
  const int south = 1 + rings * n;
  m.vertices.row(0) << 0, 0, radius;
  m.vertices.row(south) << 0, 0, -radius;
  for (int k = 0; k < rings; ++k) {
    const double polar = EIGEN_PI * (k + 1) / bands;
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * EIGEN_PI * i / n;
      m.vertices.row(1 + k * n + i) << radius * std::sin(polar) * std::cos(a),
          radius * std::sin(polar) * std::sin(a), radius * std::cos(polar);
    }
  }
  m.faces.resize(2 * n * rings, 3);
  int row = 0;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.faces.row(row++) << 0, 1 + i, 1 + j;
    for (int k = 0; k + 1 < rings; ++k) {
      const int upper = 1 + k * n, lower = 1 + (k + 1) * n;
      add_quad(m.faces, row, lower + i, lower + j, upper + j, upper + i);
    }
    const int last = 1 + (rings - 1) * n;
    m.faces.row(row++) << south, last + j, last + i;
  }
  return m;
}

}  // namespace hood_cloth
