#include "hood_cloth/physics/cloth.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {
namespace {

// Whether face `f` visits a then b in its winding order.
bool traverses(const Triangles& faces, int f, int a, int b) {
  for (int k = 0; k < 3; ++k) {
    if (faces(f, k) == a && faces(f, (k + 1) % 3) == b) return true;
  }
  return false;
}

}  // namespace

bool ClothModel::is_pinned(int v) const {
  return std::binary_search(pinned.begin(), pinned.end(), v);
}

ClothModel ClothModel::build(const TriMesh& rest_mesh, const Material& material,
                             std::vector<int> pinned, const std::string& name) {
  const std::string where = fmt::format("ClothModel::build({})", name);
  material.validate(where);
  const int n = rest_mesh.num_vertices();
  const int nf = rest_mesh.num_faces();
  if (n == 0 || nf == 0) {
    throw PhysicsError(
        fmt::format("{}: the rest mesh has {} vertices and {} triangles; need both", where, n, nf));
  }
  if (!rest_mesh.vertices.allFinite()) {
    throw PhysicsError(fmt::format("{}: the rest mesh has non-finite coordinates", where));
  }

  ClothModel model;
  model.rest = rest_mesh.vertices;
  model.faces = rest_mesh.faces;
  model.material = material;
  model.topology = build_topology(rest_mesh);  // also checks the index range
  model.rest_area = triangle_areas(model.rest, model.faces);

  model.dm_inverse.resize(nf);
  for (int f = 0; f < nf; ++f) {
    const Vec3 x0 = model.rest.row(model.faces(f, 0)).transpose();
    const Vec3 e1 = model.rest.row(model.faces(f, 1)).transpose() - x0;
    const Vec3 e2 = model.rest.row(model.faces(f, 2)).transpose() - x0;
    const Vec3 normal = e1.cross(e2);
    const double twice_area = normal.norm();
    const double longest = std::max({e1.norm(), e2.norm(), (e2 - e1).norm()});
    // A relative test: a sliver whose height is ~1e-10 of its length has no usable Dm either.
    if (!(twice_area > 1e-10 * longest * longest)) {
      throw PhysicsError(fmt::format(
          "{}: rest triangle {} (vertices {}, {}, {}) is degenerate (area {:g} m^2)", where, f,
          model.faces(f, 0), model.faces(f, 1), model.faces(f, 2), 0.5 * twice_area));
    }
    // Orthonormal basis of the triangle's plane: u along e1, v = n x u, so det(Dm) > 0.
    const Vec3 u = e1.normalized();
    const Vec3 v = (normal / twice_area).cross(u);
    Eigen::Matrix2d dm;
    dm << u.dot(e1), u.dot(e2), v.dot(e1), v.dot(e2);
    model.dm_inverse[f] = dm.inverse();
  }

  model.mass = lumped_masses(model.rest, model.faces, material.area_density);
  for (int v = 0; v < n; ++v) {
    if (!(model.mass[v] > 0.0)) {
      throw PhysicsError(fmt::format(
          "{}: vertex {} is on no triangle (zero mass); run validate_mesh first", where, v));
    }
  }

  std::sort(pinned.begin(), pinned.end());
  pinned.erase(std::unique(pinned.begin(), pinned.end()), pinned.end());
  if (!pinned.empty() && (pinned.front() < 0 || pinned.back() >= n)) {
    const int bad = pinned.front() < 0 ? pinned.front() : pinned.back();
    throw PhysicsError(fmt::format("{}: pinned vertex {} is out of range [0, {})", where, bad, n));
  }
  model.pinned = std::move(pinned);

  const std::vector<int>& interior = model.topology.interior_edges;
  model.hinges.resize(interior.size());
  model.hinge_weight.resize(static_cast<Eigen::Index>(interior.size()));
  for (size_t h = 0; h < interior.size(); ++h) {
    const MeshEdge& e = model.topology.edges[interior[h]];
    // Order the edge as face0 winds it, so that face0 = (x0, x1, x2), face1 = (x1, x0, x3).
    const bool forward = traverses(model.faces, e.face0, e.v0, e.v1);
    const int a = forward ? e.v0 : e.v1;
    const int b = forward ? e.v1 : e.v0;
    if (!traverses(model.faces, e.face1, b, a)) {
      throw PhysicsError(fmt::format(
          "{}: triangles {} and {} beside edge ({}, {}) are inconsistently oriented; run "
          "validate_mesh first",
          where, e.face0, e.face1, e.v0, e.v1));
    }
    model.hinges[h] = {a, b, e.opposite0, e.opposite1};
    model.hinge_weight[static_cast<Eigen::Index>(h)] =
        material.bending / (4.0 * (model.rest_area[e.face0] + model.rest_area[e.face1]));
  }
  return model;
}

}  // namespace hood_cloth
