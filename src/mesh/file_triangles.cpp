// The polygon splitting and vertex culling of the project's own mesh file readers.
#include "file_triangles.h"

#include <algorithm>
#include <cctype>

namespace hood_cloth {
namespace detail {

void triangulate(const std::vector<int>& corners, const std::vector<Vec3>& vertices,
                 std::vector<std::array<int, 3>>& triangles) {
  const size_t n = corners.size();
  if (n < 3) return;
  if (n == 4) {
    const Vec3& a = vertices[corners[0]];
    const Vec3& b = vertices[corners[1]];
    const Vec3& c = vertices[corners[2]];
    const Vec3& d = vertices[corners[3]];
    // The diagonal a-c is inside the quad when b and d lie on opposite sides of it.
    const Vec3 normal = (c - a).cross(d - b);
    const double side_b = normal.dot((c - a).cross(b - a));
    const double side_d = normal.dot((c - a).cross(d - a));
    if (!(side_b * side_d > 0.0)) {
      triangles.push_back({corners[0], corners[1], corners[2]});
      triangles.push_back({corners[0], corners[2], corners[3]});
    } else {
      triangles.push_back({corners[1], corners[2], corners[3]});
      triangles.push_back({corners[1], corners[3], corners[0]});
    }
    return;
  }
  for (size_t k = 1; k + 1 < n; ++k) triangles.push_back({corners[0], corners[k], corners[k + 1]});
}

void keep_used_vertices(FileTriangles& mesh) {
  std::vector<int> new_index(mesh.vertices.size(), -1);
  for (const auto& t : mesh.triangles) {
    for (const int v : t) new_index[v] = 0;
  }
  int kept = 0;
  for (size_t v = 0; v < new_index.size(); ++v) {
    if (new_index[v] < 0) continue;
    mesh.vertices[kept] = mesh.vertices[v];
    new_index[v] = kept++;
  }
  mesh.vertices.resize(kept);
  for (auto& t : mesh.triangles) {
    for (int& v : t) v = new_index[v];
  }
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(x & 0xff) == std::tolower(y & 0xff);
         });
}

}  // namespace detail
}  // namespace hood_cloth
