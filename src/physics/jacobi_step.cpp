#include "hood_cloth/physics/jacobi_step.h"

#include <fmt/format.h>

#include "elements.h"

namespace hood_cloth {

Eigen::VectorXd jacobi_stiffness_coefficients(const ClothModel& geometry) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(geometry.num_vertices());
  for (int f = 0; f < geometry.num_faces(); ++f) {
    // F = (x1 - x0) D.row(0) + (x2 - x0) D.row(1), D = Dm^-1: the shape-function gradients.
    const Eigen::Matrix2d& d = geometry.dm_inverse[f];
    const Eigen::RowVector2d g1 = d.row(0), g2 = d.row(1), g0 = -(g1 + g2);
    const double area = geometry.rest_area[f];
    c[geometry.faces(f, 0)] += area * g0.squaredNorm();
    c[geometry.faces(f, 1)] += area * g1.squaredNorm();
    c[geometry.faces(f, 2)] += area * g2.squaredNorm();
  }
  return c;
}

void jacobi_step(const ClothModel& geometry, const Eigen::VectorXd& coefficients,
                 const Material& material, const Eigen::VectorXd& mass, double thickness,
                 double gravity, double dt, const Points& x, Points* step) {
  const int n = geometry.num_vertices();
  if (x.rows() != n || mass.size() != n || coefficients.size() != n) {
    throw PhysicsError(fmt::format(
        "jacobi_step: x has {} rows, mass {} and coefficients {} entries; the garment has {} "
        "vertices",
        x.rows(), mass.size(), coefficients.size(), n));
  }
  if (!(dt > 0.0) || !(mass.minCoeff() > 0.0)) {
    throw PhysicsError(fmt::format("jacobi_step: dt ({} s) and every mass must be > 0", dt));
  }
  if (step->rows() != n) step->resize(n, 3);
  Points& g = *step;  // the gradient first, then divided in place
  g.setZero();
  physics_detail::Vec9 g9;
  for (int f = 0; f < geometry.num_faces(); ++f) {
    const int a = geometry.faces(f, 0), b = geometry.faces(f, 1), d = geometry.faces(f, 2);
    physics_detail::stretch_element(
        x.row(a).transpose(), x.row(b).transpose(), x.row(d).transpose(), geometry.dm_inverse[f],
        geometry.rest_area[f] * thickness, material.mu, material.lambda, &g9, nullptr);
    g.row(a) += g9.segment<3>(0).transpose();
    g.row(b) += g9.segment<3>(3).transpose();
    g.row(d) += g9.segment<3>(6).transpose();
  }
  const double bend_scale = material.bending / geometry.material.bending;
  physics_detail::Vec12 g12;
  for (size_t h = 0; h < geometry.hinges.size(); ++h) {
    const std::array<int, 4>& v = geometry.hinges[h];
    physics_detail::bend_element(x.row(v[0]).transpose(), x.row(v[1]).transpose(),
                                 x.row(v[2]).transpose(), x.row(v[3]).transpose(),
                                 bend_scale * geometry.hinge_weight[static_cast<Eigen::Index>(h)],
                                 &g12, nullptr);
    for (int k = 0; k < 4; ++k) g.row(v[k]) += g12.segment<3>(3 * k).transpose();
  }
  const double stiffness = thickness * (2.0 * material.mu + material.lambda);
  for (int v = 0; v < n; ++v) {
    g(v, 2) += mass[v] * gravity;
    g.row(v) *= -1.0 / (mass[v] / (dt * dt) + stiffness * coefficients[v]);
  }
}

}  // namespace hood_cloth
