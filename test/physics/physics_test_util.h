// Small meshes, bodies and finite-difference helpers shared by the physics tests.
#pragma once

#include <Eigen/Sparse>

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <limits>
#include <vector>

#include "../common/grid_mesh.h"
#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/physics/potential.h"

namespace hood_cloth {
namespace test {

/// Flat nx x ny vertex grid of size sx x sy (m) in the plane z = 0 (centred on the origin),
/// triangles counter-clockwise seen from +z, diagonals alternating.
inline TriMesh grid_mesh(int nx, int ny, double sx, double sy) {
  TriMesh m;
  m.vertices.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      m.vertices.row(j * nx + i) << sx * (static_cast<double>(i) / (nx - 1) - 0.5),
          sy * (static_cast<double>(j) / (ny - 1) - 0.5), 0.0;
    }
  }
  m.faces = testing::alternating_grid_faces(nx, ny);
  return m;
}

/// Dense symmetric matrix of a term's (or a sum of terms') triplets.
inline Eigen::MatrixXd dense(const std::vector<Eigen::Triplet<double>>& entries, int dofs) {
  Eigen::SparseMatrix<double> s(dofs, dofs);
  s.setFromTriplets(entries.begin(), entries.end());
  return Eigen::MatrixXd(s);
}

/// Central finite-difference gradient of `f` (a callable Points -> double) at x with step h.
template <class F>
Eigen::VectorXd fd_gradient(F&& f, const Points& x, double h) {
  Eigen::VectorXd g(x.size());
  Points y = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    double* p = y.data() + i;
    const double orig = *p;
    *p = orig + h;
    const double fp = f(y);
    *p = orig - h;
    const double fm = f(y);
    *p = orig;
    g[i] = (fp - fm) / (2.0 * h);
  }
  return g;
}

/// Central finite-difference Jacobian of `g` (a callable Points -> VectorXd) at x with step h.
template <class G>
Eigen::MatrixXd fd_jacobian(G&& g, const Points& x, double h) {
  Eigen::MatrixXd jac(x.size(), x.size());
  Points y = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    double* p = y.data() + i;
    const double orig = *p;
    *p = orig + h;
    const Eigen::VectorXd gp = g(y);
    *p = orig - h;
    const Eigen::VectorXd gm = g(y);
    *p = orig;
    jac.col(i) = (gp - gm) / (2.0 * h);
  }
  return jac;
}

/// Signed distance of p to a closed convex mesh with outward faces: max over the face planes
/// (exact inside, a lower bound of the distance outside).
inline double convex_signed_distance(const TriMesh& body, const Vec3& p) {
  double best = -std::numeric_limits<double>::infinity();
  for (int f = 0; f < body.num_faces(); ++f) {
    const Vec3 a = body.vertices.row(body.faces(f, 0)).transpose();
    const Vec3 b = body.vertices.row(body.faces(f, 1)).transpose();
    const Vec3 c = body.vertices.row(body.faces(f, 2)).transpose();
    const Vec3 n = (b - a).cross(c - a).normalized();
    best = std::max(best, n.dot(p - a));
  }
  return best;
}

// Threads of this process now (/proc/self/task).
inline int process_threads() {
  return static_cast<int>(std::distance(std::filesystem::directory_iterator("/proc/self/task"),
                                        std::filesystem::directory_iterator{}));
}

}  // namespace test
}  // namespace hood_cloth
