// validate_mesh(): checks in order of how fundamental they are, so that the first failure named
// is the root cause (a NaN vertex would otherwise show up as a zero-area triangle).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "half_edges.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth {
namespace {

[[noreturn]] void fail(const std::string& name, const std::string& reason) {
  throw MeshError(fmt::format("{}: {}", name, reason));
}

void check_structure(const TriMesh& mesh, const std::string& name) {
  if (mesh.num_vertices() == 0) fail(name, "mesh has no vertices");
  if (mesh.num_faces() == 0) fail(name, "mesh has no triangles");
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (!mesh.vertices.row(v).allFinite()) {
      fail(name, fmt::format("vertex {} has a non-finite coordinate ({}, {}, {})", v,
                             mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2)));
    }
  }
  const int n = mesh.num_vertices();
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces(f, k);
      if (v < 0 || v >= n) {
        fail(name, fmt::format("triangle {} references vertex {}, out of range [0, {})", f, v, n));
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (mesh.faces(f, k) == mesh.faces(f, (k + 1) % 3)) {
        fail(name, fmt::format("triangle {} repeats vertex {}", f, mesh.faces(f, k)));
      }
    }
  }
}

/// Removes (or reports) triangles below the area threshold; `original` maps kept rows to the
/// caller's triangle numbers.
int remove_degenerate(const Points& x, Triangles& faces, std::vector<int>& original,
                      const std::string& name, const MeshValidationOptions& options) {
  const Eigen::VectorXd areas = triangle_areas(x, faces);
  int kept = 0;
  for (int f = 0; f < faces.rows(); ++f) {
    if (areas[f] >= options.min_triangle_area) {
      faces.row(kept) = faces.row(f);
      original[kept] = original[f];
      ++kept;
    } else if (!options.remove_degenerate) {
      fail(name, fmt::format("triangle {} has zero area ({} m^2 < min_triangle_area {} m^2)",
                             original[f], areas[f], options.min_triangle_area));
    }
  }
  const int removed = static_cast<int>(faces.rows()) - kept;
  if (kept == 0) {
    fail(name, fmt::format("all {} triangles have zero area (< min_triangle_area {} m^2)", removed,
                           options.min_triangle_area));
  }
  faces.conservativeResize(kept, 3);
  original.resize(kept);
  return removed;
}

void check_duplicates(const Triangles& faces, const std::vector<int>& original,
                      const std::string& name) {
  std::vector<std::pair<std::array<int, 3>, int>> keyed(faces.rows());
  for (int f = 0; f < faces.rows(); ++f) {
    keyed[f].first = {faces(f, 0), faces(f, 1), faces(f, 2)};
    std::sort(keyed[f].first.begin(), keyed[f].first.end());
    keyed[f].second = f;
  }
  std::sort(keyed.begin(), keyed.end());
  for (size_t i = 1; i < keyed.size(); ++i) {
    if (keyed[i].first == keyed[i - 1].first) {
      const auto& v = keyed[i].first;
      fail(name,
           fmt::format("triangles {} and {} are duplicates (both use vertices {}, {}, {})",
                       original[keyed[i - 1].second], original[keyed[i].second], v[0], v[1], v[2]));
    }
  }
}

/// Pairs of triangles across interior edges, with whether their windings agree there.
struct FaceLink {
  int other;
  bool flip;   // true when the two triangles run the shared edge in the same direction
  int lo, hi;  // the shared edge, for messages
};

/// Checks that no edge has more than two triangles and returns, in CSR form, the triangles
/// adjacent to each triangle.
void link_faces(const Triangles& faces, const std::vector<int>& original, const std::string& name,
                std::vector<int>& offsets, std::vector<FaceLink>& links) {
  const std::vector<detail::HalfEdge> sides = detail::sorted_half_edges(faces);
  std::vector<std::pair<int, FaceLink>> pairs;
  for (size_t i = 0; i < sides.size();) {
    size_t j = i + 1;
    while (j < sides.size() && sides[j].lo == sides[i].lo && sides[j].hi == sides[i].hi) ++j;
    if (j - i > 2) {
      std::string list;
      for (size_t s = i; s < j; ++s) {
        list += fmt::format("{}{}", s == i ? "" : ", ", original[sides[s].face]);
      }
      fail(name,
           fmt::format("edge ({}, {}) is non-manifold: shared by {} triangles ({}), at most 2 "
                       "allowed",
                       sides[i].lo, sides[i].hi, j - i, list));
    }
    if (j - i == 2) {
      const detail::HalfEdge& a = sides[i];
      const detail::HalfEdge& b = sides[i + 1];
      const bool flip = detail::runs_forward(faces, a) == detail::runs_forward(faces, b);
      pairs.push_back({a.face, {b.face, flip, a.lo, a.hi}});
      pairs.push_back({b.face, {a.face, flip, a.lo, a.hi}});
    }
    i = j;
  }
  offsets.assign(faces.rows() + 1, 0);
  for (const auto& p : pairs) ++offsets[p.first + 1];
  for (int f = 0; f < faces.rows(); ++f) offsets[f + 1] += offsets[f];
  links.resize(pairs.size());
  std::vector<int> fill(offsets.begin(), offsets.end() - 1);
  for (const auto& p : pairs) links[fill[p.first]++] = p.second;
}

/// Gives every edge-connected set of triangles one orientation, that of its majority. Returns the
/// number of triangles flipped (or fails where options forbid it).
int orient(Triangles& faces, const std::vector<int>& original, const std::string& name,
           const MeshValidationOptions& options) {
  std::vector<int> offsets;
  std::vector<FaceLink> links;
  link_faces(faces, original, name, offsets, links);

  const int num_faces = static_cast<int>(faces.rows());
  std::vector<int> parity(num_faces, -1);  // 1: flip relative to the seed of its component
  std::vector<int> component;
  std::vector<bool> flip(num_faces, false);
  for (int seed = 0; seed < num_faces; ++seed) {
    if (parity[seed] >= 0) continue;
    parity[seed] = 0;
    component.assign(1, seed);
    int flipped = 0;
    for (size_t head = 0; head < component.size(); ++head) {
      const int f = component[head];
      for (int l = offsets[f]; l < offsets[f + 1]; ++l) {
        const FaceLink& link = links[l];
        const int want = parity[f] ^ static_cast<int>(link.flip);
        if (parity[link.other] < 0) {
          parity[link.other] = want;
          flipped += want;
          component.push_back(link.other);
        } else if (parity[link.other] != want) {
          fail(name, fmt::format("the surface containing triangle {} is not orientable (like a "
                                 "Moebius strip): no winding agrees across edge ({}, {})",
                                 original[seed], link.lo, link.hi));
        }
      }
    }
    // Flip the minority, so that one stray triangle is corrected rather than the surface.
    const bool invert = 2 * flipped > static_cast<int>(component.size());
    for (const int f : component) flip[f] = (parity[f] == 1) != invert;
  }

  int count = 0;
  for (int f = 0; f < num_faces; ++f) {
    if (!flip[f]) continue;
    if (!options.fix_orientation) {
      // Name a neighbour that keeps its winding, so the message points at a disagreeing pair.
      for (int l = offsets[f]; l < offsets[f + 1]; ++l) {
        if (!flip[links[l].other]) {
          fail(name, fmt::format("triangle {} is oriented inconsistently with triangle {} across "
                                 "edge ({}, {})",
                                 original[f], original[links[l].other], links[l].lo, links[l].hi));
        }
      }
      fail(name,
           fmt::format("triangle {} is oriented inconsistently with its neighbours", original[f]));
    }
    std::swap(faces(f, 1), faces(f, 2));
    ++count;
  }
  return count;
}

/// Removes (or reports) vertices no triangle uses, re-indexing `faces`.
int remove_unreferenced(Points& x, Triangles& faces, const std::string& name,
                        const MeshValidationOptions& options) {
  const int n = static_cast<int>(x.rows());
  std::vector<int> new_index(n, -1);
  for (int f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) new_index[faces(f, k)] = 0;
  }
  int kept = 0;
  for (int v = 0; v < n; ++v) {
    if (new_index[v] < 0) {
      if (!options.remove_unreferenced) {
        fail(name, fmt::format("vertex {} is referenced by no triangle", v));
      }
      continue;
    }
    new_index[v] = kept;
    x.row(kept++) = x.row(v);
  }
  if (kept == n) return 0;
  x.conservativeResize(kept, 3);
  for (int f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) faces(f, k) = new_index[faces(f, k)];
  }
  return n - kept;
}

}  // namespace

MeshRepairReport validate_mesh(TriMesh& mesh, const std::string& name,
                               const MeshValidationOptions& options) {
  if (!std::isfinite(options.min_triangle_area) || options.min_triangle_area < 0.0) {
    fail(name, fmt::format("min_triangle_area must be finite and >= 0 m^2, got {}",
                           options.min_triangle_area));
  }
  check_structure(mesh, name);

  // Repairs work on copies so that `mesh` is untouched when a later check fails.
  TriMesh out = mesh;
  std::vector<int> original(out.num_faces());
  for (int f = 0; f < out.num_faces(); ++f) original[f] = f;

  MeshRepairReport report;
  report.removed_degenerate_triangles =
      remove_degenerate(out.vertices, out.faces, original, name, options);
  check_duplicates(out.faces, original, name);
  report.flipped_triangles = orient(out.faces, original, name, options);
  // Last, so that vertex numbers in every earlier message are the caller's.
  report.removed_unreferenced_vertices =
      remove_unreferenced(out.vertices, out.faces, name, options);
  report.connected_components = build_topology(out).num_components;
  mesh = std::move(out);
  return report;
}

}  // namespace hood_cloth
