// Per-element energy kernels of the incremental potential (value, gradient, Hessian), private to
// the physics library. Vectors are vertex-major over the element's vertices.
#pragma once

#include <Eigen/Core>

#include "hood_cloth/core/types.h"

namespace hood_cloth {
namespace physics_detail {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

/// StVK membrane energy of one triangle with current vertices x0, x1, x2 (m): area_thickness *
/// psi(F), F = [x1 - x0, x2 - x0] dm_inverse, psi = mu |G|^2 + lambda/2 tr(G)^2,
/// G = (F^T F - I) / 2. Writes the gradient (J/m) and the exact Hessian (J/m^2) when non-null.
double stretch_element(const Vec3& x0, const Vec3& x1, const Vec3& x2,
                       const Eigen::Matrix2d& dm_inverse, double area_thickness, double mu,
                       double lambda, Vec9* grad, Mat9* hess);

/// Signed dihedral angle of the hinge (x0, x1, x2, x3) (see ClothModel::hinges), with its
/// gradient and exact Hessian (Tamstorf & Grinspun 2013, "Discrete bending forces and their
/// Jacobians") when non-null. On a degenerate hinge (zero-length edge or a face whose height is
/// below 1e-8 of its longest edge) the angle comes from atan2 on whatever normals exist and its
/// derivatives are zero: the angle is singular there, and zero keeps everything finite.
/// Returns whether the hinge was regular.
bool dihedral_angle(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, double* theta,
                    Vec12* grad, Mat12* hess);

/// Bending energy weight * l^2 * theta^2 / 2 of a hinge, l = |x1 - x0|, with gradient and exact
/// Hessian when non-null.
double bend_element(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, double weight,
                    Vec12* grad, Mat12* hess);

/// Replaces the symmetric matrix `m` by its projection onto the positive semi-definite cone
/// (eigen-decomposition, negative eigenvalues set to zero). A matrix with non-finite entries
/// becomes zero.
template <int N>
void project_psd(Eigen::Matrix<double, N, N>& m);

/// project_psd for the Hessian of an energy of K vertices that is invariant under translations
/// (stretch, bend): such a matrix is zero on the three translations, which are therefore
/// eigenvectors of eigenvalue 0, and its other eigenpairs live in their orthogonal complement. The
/// decomposition is computed there (3(K-1) square instead of 3K, about (1 - 1/K)^3 of the cost),
/// with the same positive-definiteness certificate; the result equals project_psd's up to
/// rounding.
template <int K>
void project_psd_translation_invariant(Eigen::Matrix<double, 3 * K, 3 * K>& m);

}  // namespace physics_detail
}  // namespace hood_cloth
