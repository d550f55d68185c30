#include "hood_cloth/assets/shapes.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hood_cloth::assets {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Appends the triangles between rows `a` and `b` (vertex indices into `x`): a zipper that walks
// both rows, each step advancing the row whose next vertex gives the shorter diagonal. Closed
// rows start at the vertex of `b` nearest to a[0] and wrap around.
void zip_rows(const std::vector<int>& a, const std::vector<int>& b, bool closed,
              const std::vector<Vec3>& x, std::vector<Eigen::Vector3i>& out) {
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  int j0 = 0;
  if (closed) {
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < nb; ++j) {
      const double d = (x[b[j]] - x[a[0]]).squaredNorm();
      if (d < best) {
        best = d;
        j0 = j;
      }
    }
  }
  auto A = [&](int i) { return a[closed ? i % na : i]; };
  auto B = [&](int j) { return b[closed ? (j0 + j) % nb : j]; };
  // Closed rows: na + nb triangles, ending on the starting edge; open: (na-1) + (nb-1).
  const int end_i = closed ? na : na - 1, end_j = closed ? nb : nb - 1;
  int i = 0, j = 0;
  while (i < end_i || j < end_j) {
    bool advance_a;
    if (i == end_i) {
      advance_a = false;
    } else if (j == end_j) {
      advance_a = true;
    } else {
      advance_a = (x[A(i + 1)] - x[B(j)]).squaredNorm() <= (x[A(i)] - x[B(j + 1)]).squaredNorm();
    }
    if (advance_a) {
      out.emplace_back(A(i), A(i + 1), B(j));
      ++i;
    } else {
      out.emplace_back(A(i), B(j + 1), B(j));
      ++j;
    }
  }
}

TriMesh to_mesh(const std::vector<Vec3>& x, const std::vector<Eigen::Vector3i>& tris) {
  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(x.size()), 3);
  for (size_t i = 0; i < x.size(); ++i) mesh.vertices.row(static_cast<Eigen::Index>(i)) = x[i];
  mesh.faces.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f) mesh.faces.row(static_cast<Eigen::Index>(f)) = tris[f];
  return mesh;
}

// Profile of a capsule in the canonical (rho, z) half-plane, parametrised by arc length u
// from the bottom pole: arc of sphere 0, the tangent cone, arc of sphere 1.
struct Profile {
  double r0, r1, length, theta_t;  // theta_t: angle of the cone's outward normal above horizontal
  double arc0, cone, arc1;         // lengths of the three pieces

  explicit Profile(const CapsuleShape& s) : r0(s.radius0), r1(s.radius1), length(s.length) {
    theta_t = length > 0 ? std::asin((r0 - r1) / length) : 0.0;
    arc0 = r0 * (theta_t + kPi / 2);
    cone = length * std::cos(theta_t);
    arc1 = r1 * (kPi / 2 - theta_t);
  }
  double total() const { return arc0 + cone + arc1; }
  Eigen::Vector2d at(double u) const {  // (rho, z)
    if (u <= arc0) {
      const double th = -kPi / 2 + u / r0;
      return {r0 * std::cos(th), r0 * std::sin(th)};
    }
    if (u <= arc0 + cone) {
      const double w = (u - arc0) / cone;
      const Eigen::Vector2d p0(r0 * std::cos(theta_t), r0 * std::sin(theta_t));
      const Eigen::Vector2d p1(r1 * std::cos(theta_t), length + r1 * std::sin(theta_t));
      return (1 - w) * p0 + w * p1;
    }
    const double th = std::min(kPi / 2, theta_t + (u - arc0 - cone) / r1);
    return {r1 * std::cos(th), length + r1 * std::sin(th)};
  }
};

// Perimeter of the ellipse with semi-axes a, b (Ramanujan's second approximation; relative
// error below 1e-9 for the aspect ratios used here).
double ellipse_perimeter(double a, double b) {
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  return kPi * (a + b) * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h)));
}

}  // namespace

void CapsuleShape::validate(const std::string& name) const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(radius0) || !positive(radius1)) {
    throw Error(
        fmt::format("{}: capsule radii {} and {} must be finite and > 0", name, radius0, radius1));
  }
  if (!std::isfinite(length) || length < 0) {
    throw Error(fmt::format("{}: capsule length {} must be finite and >= 0", name, length));
  }
  if (length == 0 ? radius0 != radius1 : std::abs(radius0 - radius1) >= length) {
    throw Error(
        fmt::format("{}: one sphere contains the other (radii {} and {}, centres {} m apart)", name,
                    radius0, radius1, length));
  }
  if (!positive(scale.x()) || !positive(scale.y()) || !positive(scale.z())) {
    throw Error(fmt::format("{}: capsule scale ({}, {}, {}) must be finite and > 0", name,
                            scale.x(), scale.y(), scale.z()));
  }
  if (!placement.matrix().allFinite()) {
    throw Error(fmt::format("{}: capsule placement is not finite", name));
  }
}

double CapsuleShape::radius_at(double z) const {
  if (!(z >= z_min() && z <= z_max())) return 0.0;
  const Profile p(*this);
  const double z0 = radius0 * std::sin(p.theta_t);           // end of the bottom arc
  const double z1 = length + radius1 * std::sin(p.theta_t);  // start of the top arc
  if (z <= z0) return std::sqrt(std::max(0.0, radius0 * radius0 - z * z));
  if (z >= z1) return std::sqrt(std::max(0.0, radius1 * radius1 - (z - length) * (z - length)));
  const double w = (z - z0) / (z1 - z0);
  return std::cos(p.theta_t) * ((1 - w) * radius0 + w * radius1);
}

TriMesh tessellate_capsule(const CapsuleShape& shape, double edge_length, const std::string& name) {
  shape.validate(name);
  if (!std::isfinite(edge_length) || edge_length <= 0) {
    throw Error(fmt::format("{}: edge length {} must be finite and > 0", name, edge_length));
  }
  const Profile profile(shape);
  const Vec3& sc = shape.scale;
  // Ring spacing is measured in the scaled solid, with the mean of the x and y scales standing
  // for the radial one.
  const double radial_scale = 0.5 * (sc.x() + sc.y());
  constexpr int kTable = 2048;
  std::vector<double> u_table(kTable + 1), s_table(kTable + 1, 0.0);
  Eigen::Vector2d prev;
  for (int i = 0; i <= kTable; ++i) {
    u_table[i] = profile.total() * i / kTable;
    const Eigen::Vector2d p = profile.at(u_table[i]);
    const Eigen::Vector2d q(radial_scale * p.x(), sc.z() * p.y());
    if (i > 0) s_table[i] = s_table[i - 1] + (q - prev).norm();
    prev = q;
  }
  const double total = s_table.back();
  // Rows of equilateral triangles are sqrt(3)/2 edge lengths apart.
  const int intervals =
      std::max(3, static_cast<int>(std::lround(total / (edge_length * 0.8660254))));

  std::vector<Vec3> x;
  std::vector<Eigen::Vector3i> tris;
  auto place = [&](double px, double py, double pz) {
    return Vec3(shape.placement * Vec3(px, py, sc.z() * pz));
  };
  x.push_back(place(0, 0, -shape.radius0));  // bottom pole
  std::vector<std::vector<int>> rings;
  for (int k = 1; k < intervals; ++k) {
    const double s = total * k / intervals;
    const auto it = std::upper_bound(s_table.begin(), s_table.end(), s);
    const size_t hi = std::min<size_t>(static_cast<size_t>(it - s_table.begin()), kTable);
    const size_t lo = hi - 1;
    const double w = (s - s_table[lo]) / std::max(1e-300, s_table[hi] - s_table[lo]);
    const Eigen::Vector2d p = profile.at((1 - w) * u_table[lo] + w * u_table[hi]);
    const double a = sc.x() * p.x(), b = sc.y() * p.x();
    const int n = std::max(6, static_cast<int>(std::lround(ellipse_perimeter(a, b) / edge_length)));
    const EllipseArc ring(a, b, 0.0, 2 * kPi);
    std::vector<int> ids;
    // Odd rings start half a spacing on, so neighbouring rings interleave.
    const double offset = (k % 2) * 0.5;
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d q = ring.point_at(ring.length() * (j + offset) / n);
      ids.push_back(static_cast<int>(x.size()));
      x.push_back(place(q.x(), q.y(), p.y()));
    }
    rings.push_back(std::move(ids));
  }
  const int top = static_cast<int>(x.size());
  x.push_back(place(0, 0, shape.length + shape.radius1));  // top pole
  // Rings run counter-clockwise about +z and upwards: zipped triangles face outwards.
  const auto& first = rings.front();
  for (size_t j = 0; j < first.size(); ++j) {
    tris.emplace_back(0, first[(j + 1) % first.size()], first[j]);
  }
  for (size_t r = 0; r + 1 < rings.size(); ++r) zip_rows(rings[r], rings[r + 1], true, x, tris);
  const auto& last = rings.back();
  for (size_t j = 0; j < last.size(); ++j) {
    tris.emplace_back(last[j], last[(j + 1) % last.size()], top);
  }
  return to_mesh(x, tris);
}

MassProperties mass_properties(const TriMesh& mesh, double density, const std::string& name) {
  if (!std::isfinite(density) || density <= 0) {
    throw Error(fmt::format("{}: density {} must be finite and > 0", name, density));
  }
  // Signed tetrahedra (origin, a, b, c): volume det/6, first moment V (a+b+c)/4, second
  // moment V/20 (sum_k v_k v_k^T + s s^T) with s = a + b + c.
  double volume = 0;
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    const double v = a.dot(b.cross(c)) / 6.0;
    const Vec3 s = a + b + c;
    volume += v;
    first += v * s / 4.0;
    second +=
        v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (!(volume > 0)) {
    throw Error(fmt::format("{}: enclosed volume {} m^3 is not positive (open or inward mesh)",
                            name, volume));
  }
  MassProperties out;
  out.volume = volume;
  out.mass = density * volume;
  out.com = first / volume;
  // Second moment about the centre of mass, then I = tr(C) Id - C.
  const Mat3 c_com = density * (second - volume * out.com * out.com.transpose());
  out.inertia = c_com.trace() * Mat3::Identity() - c_com;
  return out;
}

TriMesh stitch_rows(const std::vector<std::vector<Vec3>>& rows, bool closed_rows,
                    const std::string& name) {
  if (rows.size() < 2) throw Error(fmt::format("{}: {} rows, need at least 2", name, rows.size()));
  const size_t min_points = closed_rows ? 3 : 2;
  std::vector<Vec3> x;
  std::vector<std::vector<int>> ids(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    if (rows[r].size() < min_points) {
      throw Error(fmt::format("{}: row {} has {} points, need at least {}", name, r, rows[r].size(),
                              min_points));
    }
    for (const Vec3& p : rows[r]) {
      ids[r].push_back(static_cast<int>(x.size()));
      x.push_back(p);
    }
  }
  std::vector<Eigen::Vector3i> tris;
  for (size_t r = 0; r + 1 < rows.size(); ++r) zip_rows(ids[r], ids[r + 1], closed_rows, x, tris);
  return to_mesh(x, tris);
}

EllipseArc::EllipseArc(double a, double b, double t0, double t1) : a_(a), b_(b) {
  if (!(std::isfinite(a) && a > 0 && std::isfinite(b) && b > 0 && std::isfinite(t0) &&
        std::isfinite(t1) && t1 > t0)) {
    throw Error(
        fmt::format("ellipse arc: semi-axes {}, {} must be > 0 and t1 {} > t0 {}", a, b, t1, t0));
  }
  constexpr int kSamples = 2048;
  t_.resize(kSamples + 1);
  s_.assign(kSamples + 1, 0.0);
  Eigen::Vector2d prev(a * std::cos(t0), b * std::sin(t0));
  for (int i = 0; i <= kSamples; ++i) {
    t_[i] = t0 + (t1 - t0) * i / kSamples;
    const Eigen::Vector2d p(a * std::cos(t_[i]), b * std::sin(t_[i]));
    if (i > 0) s_[i] = s_[i - 1] + (p - prev).norm();
    prev = p;
  }
  length_ = s_.back();
}

double EllipseArc::parameter_at(double s) const {
  s = std::clamp(s, 0.0, length_);
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  const size_t hi = std::min(static_cast<size_t>(it - s_.begin()), s_.size() - 1);
  const size_t lo = hi == 0 ? 0 : hi - 1;
  const double ds = s_[hi] - s_[lo];
  const double w = ds > 0 ? (s - s_[lo]) / ds : 0.0;
  return (1 - w) * t_[lo] + w * t_[hi];
}

Eigen::Vector2d EllipseArc::point_at(double s) const {
  const double t = parameter_at(s);
  return {a_ * std::cos(t), b_ * std::sin(t)};
}

}  // namespace hood_cloth::assets
