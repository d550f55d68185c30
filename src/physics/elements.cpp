#include "elements.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace hood_cloth {
namespace physics_detail {

double stretch_element(const Vec3& x0, const Vec3& x1, const Vec3& x2,
                       const Eigen::Matrix2d& dm_inverse, double area_thickness, double mu,
                       double lambda, Vec9* grad, Mat9* hess) {
  Eigen::Matrix<double, 3, 2> ds;
  ds.col(0) = x1 - x0;
  ds.col(1) = x2 - x0;
  const Eigen::Matrix<double, 3, 2> f = ds * dm_inverse;
  const Eigen::Matrix2d g = 0.5 * (f.transpose() * f - Eigen::Matrix2d::Identity());
  const double tr = g.trace();
  const double psi = mu * g.squaredNorm() + 0.5 * lambda * tr * tr;
  if (grad == nullptr && hess == nullptr) return area_thickness * psi;

  // Column j of F is sum_k w(k, j) x_k: the only way x enters, so dF/dx_k = w(k, j) I.
  Eigen::Matrix<double, 3, 2> w;
  w.row(1) = dm_inverse.row(0);
  w.row(2) = dm_inverse.row(1);
  w.row(0) = -(w.row(1) + w.row(2));
  // Second Piola-Kirchhoff stress; the first one is P = F S.
  const Eigen::Matrix2d s = 2.0 * mu * g + lambda * tr * Eigen::Matrix2d::Identity();
  if (grad != nullptr) {
    const Eigen::Matrix<double, 3, 2> p = f * s;
    for (int k = 0; k < 3; ++k) {
      grad->segment<3>(3 * k) = area_thickness * (p.col(0) * w(k, 0) + p.col(1) * w(k, 1));
    }
  }
  if (hess != nullptr) {
    // d P_i / d f_j = S_ji I + mu f_j f_i^T + mu delta_ij F F^T + lambda f_i f_j^T, with f_i the
    // columns of F (differentiate P = F S with dG = (dF^T F + F^T dF) / 2).
    const Mat3 fft = f * f.transpose();
    Mat3 dp[2][2];
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        dp[i][j] = s(j, i) * Mat3::Identity() + mu * f.col(j) * f.col(i).transpose() +
                   lambda * f.col(i) * f.col(j).transpose();
        if (i == j) dp[i][j] += mu * fft;
      }
    }
    for (int k = 0; k < 3; ++k) {
      for (int l = 0; l < 3; ++l) {
        Mat3 block = Mat3::Zero();
        for (int i = 0; i < 2; ++i) {
          for (int j = 0; j < 2; ++j) block += (w(k, i) * w(l, j)) * dp[i][j];
        }
        hess->block<3, 3>(3 * k, 3 * l) = area_thickness * block;
      }
    }
  }
  return area_thickness * psi;
}

bool dihedral_angle(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, double* theta,
                    Vec12* grad, Mat12* hess) {
  // Edges from the two edge vertices; face A = (x0, x1, x2), face B = (x1, x0, x3).
  const Vec3 e0 = x1 - x0, e1 = x2 - x0, e2 = x3 - x0, e3 = x2 - x1, e4 = x3 - x1;
  const Vec3 na_raw = e0.cross(e1);
  const Vec3 nb_raw = e2.cross(e0);
  const double l0 = e0.norm();
  const double aa = na_raw.norm();  // twice the area of face A
  const double ab = nb_raw.norm();
  // atan2 is invariant to positive scaling of both arguments: unnormalised normals suffice and
  // stay finite (atan2(0, 0) = 0) when a face is degenerate.
  const double sine = l0 > 0.0 ? e0.dot(na_raw.cross(nb_raw)) / l0 : 0.0;
  *theta = std::atan2(sine, na_raw.dot(nb_raw));

  const double l1 = e1.norm(), l2 = e2.norm(), l3 = e3.norm(), l4 = e4.norm();
  constexpr double kMinRelativeHeight = 1e-8;
  const double max_a = std::max({l0, l1, l3});
  const double max_b = std::max({l0, l2, l4});
  const bool regular = l0 > 0.0 && aa > kMinRelativeHeight * max_a * max_a &&
                       ab > kMinRelativeHeight * max_b * max_b;
  if (grad == nullptr && hess == nullptr) return regular;
  if (!regular) {
    if (grad != nullptr) grad->setZero();
    if (hess != nullptr) hess->setZero();
    return false;
  }

  const Vec3 na = na_raw / aa, nb = nb_raw / ab;
  // Cosines of the face angles at the edge vertices (1, 3: face A at x0, x1; 2, 4: face B).
  const double cos1 = e0.dot(e1) / (l0 * l1), cos2 = e0.dot(e2) / (l0 * l2);
  const double cos3 = -e0.dot(e3) / (l0 * l3), cos4 = -e0.dot(e4) / (l0 * l4);
  // Heights of the faces over each of their edges: h01 = height of x2 over e0, h1 over e1 (of
  // x1), h3 over e3 (of x0); the same for face B with 02, 2, 4.
  const double h01 = aa / l0, h1 = aa / l1, h3 = aa / l3;
  const double h02 = ab / l0, h2 = ab / l2, h4 = ab / l4;

  if (grad != nullptr) {
    grad->segment<3>(0) = (cos3 / h3) * na + (cos4 / h4) * nb;
    grad->segment<3>(3) = (cos1 / h1) * na + (cos2 / h2) * nb;
    grad->segment<3>(6) = -na / h01;
    grad->segment<3>(9) = -nb / h02;
  }
  if (hess != nullptr) {
    // In-plane unit edge normals of each face.
    const Vec3 m1 = na.cross(e1 / l1), m3 = -na.cross(e3 / l3), m01 = -na.cross(e0 / l0);
    const Vec3 m2 = -nb.cross(e2 / l2), m4 = nb.cross(e4 / l4), m02 = nb.cross(e0 / l0);
    const auto sym = [](const Mat3& m) -> Mat3 { return m + m.transpose(); };

    const Mat3 ma33 = (cos3 / (h3 * h3)) * m3 * na.transpose();
    const Mat3 ma31 = (cos3 / (h3 * h1)) * m1 * na.transpose();
    const Mat3 ma13 = (cos1 / (h1 * h3)) * m3 * na.transpose();
    const Mat3 ma30 = (cos3 / (h3 * h01)) * m01 * na.transpose();
    const Mat3 ma11 = (cos1 / (h1 * h1)) * m1 * na.transpose();
    const Mat3 ma10 = (cos1 / (h1 * h01)) * m01 * na.transpose();
    const Mat3 ba = na * m01.transpose() / (l0 * l0);
    const Mat3 na3 = na * m3.transpose() / (h01 * h3);
    const Mat3 na1 = na * m1.transpose() / (h01 * h1);
    const Mat3 na0 = na * m01.transpose() / (h01 * h01);

    const Mat3 mb44 = (cos4 / (h4 * h4)) * m4 * nb.transpose();
    const Mat3 mb42 = (cos4 / (h4 * h2)) * m2 * nb.transpose();
    const Mat3 mb24 = (cos2 / (h2 * h4)) * m4 * nb.transpose();
    const Mat3 mb40 = (cos4 / (h4 * h02)) * m02 * nb.transpose();
    const Mat3 mb22 = (cos2 / (h2 * h2)) * m2 * nb.transpose();
    const Mat3 mb20 = (cos2 / (h2 * h02)) * m02 * nb.transpose();
    const Mat3 bb = nb * m02.transpose() / (l0 * l0);
    const Mat3 nb4 = nb * m4.transpose() / (h02 * h4);
    const Mat3 nb2 = nb * m2.transpose() / (h02 * h2);
    const Mat3 nb0 = nb * m02.transpose() / (h02 * h02);

    Mat12& h = *hess;
    h.block<3, 3>(0, 0) = sym(ma33) - ba + sym(mb44) - bb;
    h.block<3, 3>(0, 3) = ma31 + ma13.transpose() + ba + mb42 + mb24.transpose() + bb;
    h.block<3, 3>(0, 6) = ma30 - na3;
    h.block<3, 3>(0, 9) = mb40 - nb4;
    h.block<3, 3>(3, 3) = sym(ma11) - ba + sym(mb22) - bb;
    h.block<3, 3>(3, 6) = ma10 - na1;
    h.block<3, 3>(3, 9) = mb20 - nb2;
    h.block<3, 3>(6, 6) = -sym(na0);
    h.block<3, 3>(6, 9).setZero();
    h.block<3, 3>(9, 9) = -sym(nb0);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < r; ++c) {
        h.block<3, 3>(3 * r, 3 * c) = h.block<3, 3>(3 * c, 3 * r).transpose();
      }
    }
    // The diagonal blocks are symmetric only up to rounding (-ba - bb is, ba alone is not).
    h = 0.5 * (h + h.transpose()).eval();
  }
  return true;
}

double bend_element(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, double weight,
                    Vec12* grad, Mat12* hess) {
  double theta = 0.0;
  Vec12 dtheta;
  Mat12 ddtheta;
  const bool derivatives = grad != nullptr || hess != nullptr;
  dihedral_angle(x0, x1, x2, x3, &theta, derivatives ? &dtheta : nullptr,
                 hess != nullptr ? &ddtheta : nullptr);
  const Vec3 e = x1 - x0;
  const double len2 = e.squaredNorm();
  const double energy = 0.5 * weight * len2 * theta * theta;
  if (!derivatives) return energy;

  // E = w/2 L theta^2 with L = |x1 - x0|^2.
  Vec12 dlen2 = Vec12::Zero();
  dlen2.segment<3>(0) = -2.0 * e;
  dlen2.segment<3>(3) = 2.0 * e;
  if (grad != nullptr) {
    *grad = (0.5 * weight * theta * theta) * dlen2 + (weight * len2 * theta) * dtheta;
  }
  if (hess != nullptr) {
    Mat12& h = *hess;
    h = (weight * len2) * (dtheta * dtheta.transpose() + theta * ddtheta);
    h += (weight * theta) * (dlen2 * dtheta.transpose() + dtheta * dlen2.transpose());
    const double c = weight * theta * theta;  // (w/2) theta^2 times the 2 of d2L
    for (int i = 0; i < 3; ++i) {
      h(i, i) += c;
      h(3 + i, 3 + i) += c;
      h(i, 3 + i) -= c;
      h(3 + i, i) -= c;
    }
  }
  return energy;
}

template <int N>
void project_psd(Eigen::Matrix<double, N, N>& m) {
  if (!m.allFinite()) {
    m.setZero();
    return;
  }
  // Cheap certificate first (~1/10 of the eigen-decomposition): a Cholesky factorization of
  // m + sigma I proves every eigenvalue of m > -sigma. sigma = 1e-11 max|m_ij| sits far above the
  // factorization's own rounding (~N 1e-16 |m|) and far below anything that matters next to the
  // inertia term, so exactly semi-definite blocks (the rigid-motion null space) pass unchanged.
  const double sigma = 1e-11 * m.cwiseAbs().maxCoeff();
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(m + Eigen::Matrix<double, N, N>::Identity() *
                                                            sigma);
  if (llt.info() == Eigen::Success) return;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(m);
  if (eig.info() != Eigen::Success) {
    m.setZero();
    return;
  }
  if (eig.eigenvalues().minCoeff() >= 0.0) return;
  m = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
      eig.eigenvectors().transpose();
}

namespace {

// Orthonormal basis (3K x 3(K-1)) of the complement of the translations of K vertices: the
// Helmert basis of the vectors orthogonal to (1, ..., 1), times the 3 x 3 identity.
template <int K>
Eigen::Matrix<double, 3 * K, 3 * (K - 1)> translation_complement() {
  Eigen::Matrix<double, 3 * K, 3 * (K - 1)> q = Eigen::Matrix<double, 3 * K, 3 * (K - 1)>::Zero();
  for (int j = 0; j + 1 < K; ++j) {
    const double s = 1.0 / std::sqrt(static_cast<double>((j + 1) * (j + 2)));
    for (int i = 0; i < 3; ++i) {
      for (int v = 0; v <= j; ++v) q(3 * v + i, 3 * j + i) = s;
      q(3 * (j + 1) + i, 3 * j + i) = -(j + 1) * s;
    }
  }
  return q;
}

}  // namespace

template <int K>
void project_psd_translation_invariant(Eigen::Matrix<double, 3 * K, 3 * K>& m) {
  constexpr int kR = 3 * (K - 1);
  using Reduced = Eigen::Matrix<double, kR, kR>;
  if (!m.allFinite()) {
    m.setZero();
    return;
  }
  static const Eigen::Matrix<double, 3 * K, kR> q = translation_complement<K>();
  // The certificate of project_psd: the full matrix plus sigma I is positive definite iff the
  // reduced one plus sigma I is (the translations contribute the eigenvalue sigma).
  const double sigma = 1e-11 * m.cwiseAbs().maxCoeff();
  // Coefficient-based products: at these sizes the blocked GEMM kernel costs more than it saves.
  const Eigen::Matrix<double, kR, 3 * K> qt_m = q.transpose().lazyProduct(m);
  const Reduced reduced = qt_m.lazyProduct(q);
  const Eigen::LLT<Reduced> llt(reduced + Reduced::Identity() * sigma);
  if (llt.info() == Eigen::Success) return;
  const Eigen::SelfAdjointEigenSolver<Reduced> eig(reduced);
  if (eig.info() != Eigen::Success) {
    m.setZero();
    return;
  }
  if (eig.eigenvalues().minCoeff() >= 0.0) return;
  const Eigen::Matrix<double, 3 * K, kR> vectors = q.lazyProduct(eig.eigenvectors());
  const Eigen::Matrix<double, 3 * K, kR> scaled =
      vectors * eig.eigenvalues().cwiseMax(0.0).asDiagonal();
  m.noalias() = scaled.lazyProduct(vectors.transpose());
}

template void project_psd<3>(Eigen::Matrix<double, 3, 3>&);
template void project_psd<9>(Eigen::Matrix<double, 9, 9>&);
template void project_psd<12>(Eigen::Matrix<double, 12, 12>&);
template void project_psd_translation_invariant<3>(Eigen::Matrix<double, 9, 9>&);
template void project_psd_translation_invariant<4>(Eigen::Matrix<double, 12, 12>&);

}  // namespace physics_detail
}  // namespace hood_cloth
