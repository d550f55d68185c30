// Shared by the peers: frames between two body frames, lumped vertex masses.
#pragma once

#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth::peers {

/// The pose a fraction `a` in [0, 1] of the way from `a0` to `a1`: translation lerp, rotation
/// slerp (the body moves at constant velocity over a step, as the project's step assumes).
inline Isometry interpolate(const Isometry& a0, const Isometry& a1, double a) {
  const Eigen::Quaterniond q0(a0.rotation()), q1(a1.rotation());
  Isometry out = Isometry::Identity();
  out.linear() = q0.slerp(a, q1).toRotationMatrix();
  out.translation() = (1 - a) * a0.translation() + a * a1.translation();
  return out;
}

/// Lumped vertex masses (kg): area_density * (area of the vertex's triangles) / 3, as the
/// project's ClothModel.
inline std::vector<double> lumped_masses(const TriMesh& mesh, double area_density) {
  std::vector<double> mass(static_cast<size_t>(mesh.vertices.rows()), 0.0);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    const double third = area_density * 0.5 * (b - a).cross(c - a).norm() / 3.0;
    for (int k = 0; k < 3; ++k) mass[static_cast<size_t>(mesh.faces(f, k))] += third;
  }
  return mass;
}

}  // namespace hood_cloth::peers
