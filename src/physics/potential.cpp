#include "hood_cloth/physics/potential.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "elements.h"

namespace hood_cloth {

using physics_detail::Mat12;
using physics_detail::Mat9;
using physics_detail::Vec12;
using physics_detail::Vec9;

namespace {

Vec3 row(const Points& x, int v) { return x.row(v).transpose(); }

// The point at barycentric weights w on `face` of the body surface `vertices` (m).
Vec3 face_point(const Points& vertices, const Triangles& faces, int face, const Vec3& w) {
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < 3; ++i) p += w[i] * row(vertices, faces(face, i));
  return p;
}

// Signed distance of x to the plane of `face` through `point` on it (m); the plain distance to
// `point` where the face is degenerate (no normal).
double plane_distance(const Points& vertices, const Triangles& faces, int face, const Vec3& x,
                      const Vec3& point) {
  const Vec3 normal = face_normal(vertices, faces, face);
  return normal.squaredNorm() > 0.0 ? normal.dot(x - point) : (x - point).norm();
}

// Everything the term functions read, gathered once per call.
struct TermContext {
  const ClothModel& cloth;
  const PhysicsParams& params;
  const StepInputs& inputs;
  const Points& inertia_target;
  const std::vector<Contact>& contacts;
};

// ---- values and gradients (gradient added into *grad when non-null) ----

double stretch_energy(const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  const Triangles& faces = c.cloth.faces;
  const Material& mat = c.cloth.material;
  double energy = 0.0;
  Vec9 g;
  for (int f = 0; f < faces.rows(); ++f) {
    const int a = faces(f, 0), b = faces(f, 1), d = faces(f, 2);
    energy +=
        physics_detail::stretch_element(row(x, a), row(x, b), row(x, d), c.cloth.dm_inverse[f],
                                        c.cloth.rest_area[f] * c.params.thickness, mat.mu,
                                        mat.lambda, grad != nullptr ? &g : nullptr, nullptr);
    if (grad != nullptr) {
      grad->segment<3>(3 * a) += g.segment<3>(0);
      grad->segment<3>(3 * b) += g.segment<3>(3);
      grad->segment<3>(3 * d) += g.segment<3>(6);
    }
  }
  return energy;
}

double bend_energy(const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  double energy = 0.0;
  Vec12 g;
  for (size_t h = 0; h < c.cloth.hinges.size(); ++h) {
    const std::array<int, 4>& v = c.cloth.hinges[h];
    energy += physics_detail::bend_element(row(x, v[0]), row(x, v[1]), row(x, v[2]), row(x, v[3]),
                                           c.cloth.hinge_weight[static_cast<Eigen::Index>(h)],
                                           grad != nullptr ? &g : nullptr, nullptr);
    if (grad != nullptr) {
      for (int k = 0; k < 4; ++k) grad->segment<3>(3 * v[k]) += g.segment<3>(3 * k);
    }
  }
  return energy;
}

double gravity_energy(const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  double energy = 0.0;
  for (int v = 0; v < x.rows(); ++v) {
    const double weight = c.cloth.mass[v] * c.params.gravity;
    energy += weight * x(v, 2);
    if (grad != nullptr) (*grad)[3 * v + 2] += weight;
  }
  return energy;
}

double inertia_energy(const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  const double inv_dt2 = 1.0 / (c.inputs.dt * c.inputs.dt);
  double energy = 0.0;
  for (int v = 0; v < x.rows(); ++v) {
    const Vec3 d = row(x, v) - row(c.inertia_target, v);
    const double k = c.cloth.mass[v] * inv_dt2;
    energy += 0.5 * k * d.squaredNorm();
    if (grad != nullptr) grad->segment<3>(3 * v) += k * d;
  }
  return energy;
}

double collision_energy(const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  const double w = c.params.collision_weight, eps = c.params.collision_eps;
  double energy = 0.0;
  for (const Contact& k : c.contacts) {
    const double depth = eps - k.normal_next.dot(row(x, k.vertex) - k.point_next);
    if (depth <= 0.0) continue;
    energy += w * depth * depth * depth;
    if (grad != nullptr)
      grad->segment<3>(3 * k.vertex) -= (3.0 * w * depth * depth) * k.normal_next;
  }
  return energy;
}

// Tangential slip of a friction contact relative to the body point it is in contact with.
Vec3 tangential_slip(const TermContext& c, const Contact& k, const Points& x) {
  const Vec3 slip =
      (row(x, k.vertex) - row(*c.inputs.x_curr, k.vertex)) - (k.point_next - k.point_t);
  return slip - k.normal_next * k.normal_next.dot(slip);
}

double friction_energy(const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  const double delta = c.params.friction_smoothing;
  double energy = 0.0;
  for (const Contact& k : c.contacts) {
    if (!k.friction) continue;
    const double scale = c.params.friction_mu * c.cloth.mass[k.vertex] * c.params.gravity;
    const Vec3 st = tangential_slip(c, k, x);
    const double r = std::sqrt(st.squaredNorm() + delta * delta);
    energy += scale * (r - delta);
    if (grad != nullptr) grad->segment<3>(3 * k.vertex) += (scale / r) * st;
  }
  return energy;
}

double term_energy(int term, const TermContext& c, const Points& x, Eigen::VectorXd* grad) {
  switch (term) {
    case IncrementalPotential::kStretch:
      return stretch_energy(c, x, grad);
    case IncrementalPotential::kBend:
      return bend_energy(c, x, grad);
    case IncrementalPotential::kGravity:
      return gravity_energy(c, x, grad);
    case IncrementalPotential::kInertia:
      return inertia_energy(c, x, grad);
    case IncrementalPotential::kCollision:
      return collision_energy(c, x, grad);
    case IncrementalPotential::kFriction:
      return friction_energy(c, x, grad);
    default:
      break;
  }
  throw PhysicsError(fmt::format("IncrementalPotential: term index {} out of range [0, {})", term,
                                 IncrementalPotential::kNumTerms));
}

// ---- Hessians: element blocks handed to a sink ----

// sink(face, const Mat9&), for the faces [begin, end) (all when end < 0).
template <class Sink>
void stretch_hessian(const TermContext& c, const Points& x, bool project, Sink&& sink,
                     int begin = 0, int end = -1) {
  const Triangles& faces = c.cloth.faces;
  const Material& mat = c.cloth.material;
  if (end < 0) end = static_cast<int>(faces.rows());
  Mat9 h;
  for (int f = begin; f < end; ++f) {
    physics_detail::stretch_element(
        row(x, faces(f, 0)), row(x, faces(f, 1)), row(x, faces(f, 2)), c.cloth.dm_inverse[f],
        c.cloth.rest_area[f] * c.params.thickness, mat.mu, mat.lambda, nullptr, &h);
    if (project) physics_detail::project_psd_translation_invariant<3>(h);
    sink(f, h);
  }
}

// sink(hinge, const Mat12&), for the hinges [begin, end) (all when end < 0).
template <class Sink>
void bend_hessian(const TermContext& c, const Points& x, bool project, Sink&& sink, int begin = 0,
                  int end = -1) {
  if (end < 0) end = static_cast<int>(c.cloth.hinges.size());
  Mat12 h;
  for (size_t i = static_cast<size_t>(begin); i < static_cast<size_t>(end); ++i) {
    const std::array<int, 4>& v = c.cloth.hinges[i];
    physics_detail::bend_element(row(x, v[0]), row(x, v[1]), row(x, v[2]), row(x, v[3]),
                                 c.cloth.hinge_weight[static_cast<Eigen::Index>(i)], nullptr, &h);
    if (project) physics_detail::project_psd_translation_invariant<4>(h);
    sink(static_cast<int>(i), h);
  }
}

// sink(vertex, const Mat3&), for the per-vertex terms. All of them are PSD by construction
// (inertia: m/dt^2 I; collision: 6 w depth n n^T; friction: see below), so no projection.
template <class Sink>
void vertex_hessian(int term, const TermContext& c, const Points& x, Sink&& sink) {
  switch (term) {
    case IncrementalPotential::kGravity:
      return;  // linear
    case IncrementalPotential::kInertia: {
      const double inv_dt2 = 1.0 / (c.inputs.dt * c.inputs.dt);
      for (int v = 0; v < x.rows(); ++v) {
        sink(v, Mat3((c.cloth.mass[v] * inv_dt2) * Mat3::Identity()));
      }
      return;
    }
    case IncrementalPotential::kCollision: {
      const double w = c.params.collision_weight, eps = c.params.collision_eps;
      for (const Contact& k : c.contacts) {
        const double depth = eps - k.normal_next.dot(row(x, k.vertex) - k.point_next);
        if (depth <= 0.0) continue;
        sink(k.vertex, Mat3((6.0 * w * depth) * k.normal_next * k.normal_next.transpose()));
      }
      return;
    }
    case IncrementalPotential::kFriction: {
      // Hessian of s (r - delta), r = sqrt(|P s|^2 + delta^2): s (P / r - s_T s_T^T / r^3). On
      // s_T it is s |s_T|^2 delta^2 / r^3 >= 0, on the rest of the tangent plane s / r, on n
      // zero: PSD.
      const double delta = c.params.friction_smoothing;
      for (const Contact& k : c.contacts) {
        if (!k.friction) continue;
        const double scale = c.params.friction_mu * c.cloth.mass[k.vertex] * c.params.gravity;
        const Vec3 st = tangential_slip(c, k, x);
        const double r = std::sqrt(st.squaredNorm() + delta * delta);
        const Mat3 tangent = Mat3::Identity() - k.normal_next * k.normal_next.transpose();
        sink(k.vertex, Mat3(scale * (tangent / r - st * st.transpose() / (r * r * r))));
      }
      return;
    }
    default:
      break;
  }
  throw PhysicsError(fmt::format("IncrementalPotential: term index {} is not a vertex term", term));
}

template <int K>
void append_triplets(const int* vertices, const Eigen::Matrix<double, 3 * K, 3 * K>& h,
                     std::vector<Eigen::Triplet<double>>& out) {
  for (int a = 0; a < K; ++a) {
    for (int b = 0; b < K; ++b) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          out.emplace_back(3 * vertices[a] + i, 3 * vertices[b] + j, h(3 * a + i, 3 * b + j));
        }
      }
    }
  }
}

// Adds the element matrix `h` into the values through its precomputed slots (-1: skip).
template <int D>
void scatter(const int* slots, const Eigen::Matrix<double, D, D>& h, double* values) {
  const double* data = h.data();  // column-major, as the slots are laid out
  for (int k = 0; k < D * D; ++k) {
    if (slots[k] >= 0) values[slots[k]] += data[k];
  }
}

void check_points(const Points* p, Eigen::Index rows, const char* what, const char* where) {
  if (p == nullptr) throw PhysicsError(fmt::format("{}: {} is null", where, what));
  if (p->rows() != rows) {
    throw PhysicsError(
        fmt::format("{}: {} has {} rows, expected {}", where, what, p->rows(), rows));
  }
  if (!p->allFinite()) {
    throw PhysicsError(fmt::format("{}: {} has non-finite coordinates", where, what));
  }
}

}  // namespace

namespace {
double EnergyTerms::*const kTermMembers[IncrementalPotential::kNumTerms] = {
    &EnergyTerms::stretch, &EnergyTerms::bend,      &EnergyTerms::gravity,
    &EnergyTerms::inertia, &EnergyTerms::collision, &EnergyTerms::friction};
}  // namespace

double& EnergyTerms::operator[](int term) {
  IncrementalPotential::term_name(term);  // throws when out of range
  return this->*kTermMembers[term];
}

double EnergyTerms::operator[](int term) const {
  IncrementalPotential::term_name(term);
  return this->*kTermMembers[term];
}

const char* IncrementalPotential::term_name(int term) {
  static const char* const kNames[kNumTerms] = {"stretch", "bend",      "gravity",
                                                "inertia", "collision", "friction"};
  if (term < 0 || term >= kNumTerms) {
    throw PhysicsError(
        fmt::format("IncrementalPotential: term index {} out of range [0, {})", term, kNumTerms));
  }
  return kNames[term];
}

FreeHessianPattern FreeHessianPattern::build(const ClothModel& cloth) {
  FreeHessianPattern p;
  p.cloth = &cloth;
  const int n = cloth.num_vertices();
  p.free_index.assign(n, -1);
  for (int v = 0; v < n; ++v) {
    if (!cloth.is_pinned(v)) p.free_index[v] = p.num_free++;
  }
  const int dofs = 3 * p.num_free;

  // Free DOF of local entry 3 a + i of an element, -1 when pinned.
  const auto dof = [&p](int vertex, int i) {
    const int r = p.free_index[vertex];
    return r < 0 ? -1 : 3 * r + i;
  };
  std::vector<Eigen::Triplet<double>> entries;
  const auto collect = [&](const int* vertices, int count) {
    for (int a = 0; a < count; ++a) {
      for (int b = 0; b < count; ++b) {
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            const int r = dof(vertices[a], i), c = dof(vertices[b], j);
            if (r >= 0 && c >= 0 && r >= c) entries.emplace_back(r, c, 0.0);
          }
        }
      }
    }
  };
  for (int f = 0; f < cloth.num_faces(); ++f) collect(&cloth.faces(f, 0), 3);
  for (const std::array<int, 4>& h : cloth.hinges) collect(h.data(), 4);
  for (int v = 0; v < n; ++v) collect(&v, 1);
  p.lower.resize(dofs, dofs);
  p.lower.setFromTriplets(entries.begin(), entries.end());  // explicit zeros are kept
  p.lower.makeCompressed();

  const int* outer = p.lower.outerIndexPtr();
  const int* inner = p.lower.innerIndexPtr();
  const auto slot = [&](int r, int c) {
    const int* begin = inner + outer[c];
    const int* end = inner + outer[c + 1];
    const int* it = std::lower_bound(begin, end, r);
    if (it == end || *it != r) {
      throw PhysicsError(
          fmt::format("FreeHessianPattern::build: internal error, entry ({}, {}) missing", r, c));
    }
    return static_cast<int>(it - inner);
  };
  // Slots of a K-vertex element, column-major over its 3K x 3K matrix.
  const auto slots_of = [&](const int* vertices, int count, std::vector<int>& out) {
    const int d = 3 * count;
    for (int col = 0; col < d; ++col) {
      for (int r = 0; r < d; ++r) {
        const int gr = dof(vertices[r / 3], r % 3), gc = dof(vertices[col / 3], col % 3);
        out.push_back(gr >= 0 && gc >= 0 && gr >= gc ? slot(gr, gc) : -1);
      }
    }
  };
  p.stretch_slots.reserve(81 * static_cast<size_t>(cloth.num_faces()));
  for (int f = 0; f < cloth.num_faces(); ++f) slots_of(&cloth.faces(f, 0), 3, p.stretch_slots);
  p.bend_slots.reserve(144 * cloth.hinges.size());
  for (const std::array<int, 4>& h : cloth.hinges) slots_of(h.data(), 4, p.bend_slots);
  p.vertex_slots.reserve(9 * static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) slots_of(&v, 1, p.vertex_slots);
  p.diagonal_slots.resize(dofs);
  for (int k = 0; k < dofs; ++k) p.diagonal_slots[k] = slot(k, k);
  return p;
}

IncrementalPotential::IncrementalPotential(const ClothModel& cloth, const PhysicsParams& params)
    : cloth_(cloth), params_(params) {
  params_.validate("IncrementalPotential");
}

void IncrementalPotential::prepare(const StepInputs& inputs) {
  constexpr const char* kWhere = "IncrementalPotential::prepare";
  prepared_ = false;
  const Eigen::Index n = cloth_.num_vertices();
  check_points(inputs.x_prev, n, "x_prev", kWhere);
  check_points(inputs.x_curr, n, "x_curr", kWhere);
  if (inputs.pin_targets != nullptr) {
    if (inputs.pin_targets->rows() != n) {
      throw PhysicsError(fmt::format("{}: pin_targets has {} rows, expected {}", kWhere,
                                     inputs.pin_targets->rows(), n));
    }
    for (int v : cloth_.pinned) {
      if (!inputs.pin_targets->row(v).allFinite()) {
        throw PhysicsError(fmt::format("{}: pin target of vertex {} is not finite", kWhere, v));
      }
    }
  }
  if (!std::isfinite(inputs.dt) || inputs.dt <= 0.0) {
    throw PhysicsError(fmt::format("{}: dt must be finite and > 0 s, got {}", kWhere, inputs.dt));
  }
  const BodyFrames& body = inputs.body;
  if (body.at_t != nullptr) {
    if (body.faces == nullptr || body.bvh_at_t == nullptr) {
      throw PhysicsError(fmt::format("{}: a body needs faces and bvh_at_t", kWhere));
    }
    const Eigen::Index nb = body.at_t->rows();
    check_points(body.at_t, nb, "body.at_t", kWhere);
    check_points(body.at_next, nb, "body.at_next", kWhere);
    if (body.faces->size() > 0 && (body.faces->minCoeff() < 0 || body.faces->maxCoeff() >= nb)) {
      throw PhysicsError(fmt::format("{}: body.faces index out of range [0, {})", kWhere, nb));
    }
    if (body.bvh_at_t->num_faces() != body.faces->rows() ||
        body.bvh_at_t->vertices().rows() != nb || body.bvh_at_t->vertices() != *body.at_t) {
      throw PhysicsError(fmt::format(
          "{}: body.bvh_at_t was not built (or refitted) on body.at_t and body.faces", kWhere));
    }
  }
  inputs_ = inputs;
  inertia_target_ = 2.0 * (*inputs.x_curr) - (*inputs.x_prev);

  contacts_.clear();
  if (body.at_t != nullptr && body.faces->rows() > 0) {
    const Points& xt = *inputs.x_curr;
    for (int v = 0; v < xt.rows(); ++v) {
      const NearestFace near = body.bvh_at_t->nearest(row(xt, v), params_.contact_search_radius);
      if (near.face < 0) continue;
      const Vec3 normal_next = face_normal(*body.at_next, *body.faces, near.face);
      if (normal_next.squaredNorm() == 0.0) continue;  // degenerate at t+1: no plane
      Contact k;
      k.vertex = v;
      k.face = near.face;
      k.barycentric = near.barycentric;
      k.point_t = near.point;
      k.point_next = face_point(*body.at_next, *body.faces, near.face, near.barycentric);
      k.normal_next = normal_next;
      k.distance_t = plane_distance(*body.at_t, *body.faces, near.face, row(xt, v), near.point);
      k.friction = k.distance_t <= params_.friction_radius;
      contacts_.push_back(k);
    }
  }
  prepared_ = true;
}

int IncrementalPotential::add_contacts_at_next(const Points& x_next, const TriangleBVH& bvh_next) {
  check_x(x_next, "add_contacts_at_next");
  const BodyFrames& body = inputs_.body;
  if (body.at_t == nullptr || body.faces->rows() == 0) return 0;
  if (bvh_next.num_faces() != body.faces->rows() ||
      bvh_next.vertices().rows() != body.at_next->rows() || bvh_next.vertices() != *body.at_next) {
    throw PhysicsError(
        "IncrementalPotential::add_contacts_at_next: bvh_next was not built (or refitted) on "
        "body.at_next and body.faces");
  }
  // Contacts are grouped by vertex only loosely (prepare() adds at most one per vertex, earlier
  // refreshes append), so the faces a vertex already has are looked up in a sorted copy.
  std::vector<std::pair<int, int>> known;  // (vertex, face)
  known.reserve(contacts_.size());
  for (const Contact& k : contacts_) known.emplace_back(k.vertex, k.face);
  std::sort(known.begin(), known.end());
  int added = 0;
  for (int v = 0; v < x_next.rows(); ++v) {
    if (cloth_.is_pinned(v)) continue;
    const Vec3 x = row(x_next, v);
    const NearestFace near = bvh_next.nearest(x, params_.contact_search_radius);
    if (near.face < 0) continue;
    const Vec3 normal_next = face_normal(*body.at_next, *body.faces, near.face);
    if (normal_next.squaredNorm() == 0.0 || normal_next.dot(x - near.point) >= 0.0) continue;
    if (std::binary_search(known.begin(), known.end(), std::make_pair(v, near.face))) continue;
    Contact k;
    k.vertex = v;
    k.face = near.face;
    k.barycentric = near.barycentric;
    k.point_t = face_point(*body.at_t, *body.faces, near.face, near.barycentric);
    k.point_next = near.point;
    k.normal_next = normal_next;
    k.distance_t =
        plane_distance(*body.at_t, *body.faces, near.face, row(*inputs_.x_curr, v), k.point_t);
    k.friction = false;  // friction stays with the contact found at t
    contacts_.push_back(k);
    ++added;
  }
  return added;
}

void IncrementalPotential::check_x(const Points& x, const char* where) const {
  if (!prepared_) {
    throw PhysicsError(fmt::format("IncrementalPotential::{}: prepare() was not called", where));
  }
  if (x.rows() != cloth_.num_vertices()) {
    throw PhysicsError(fmt::format("IncrementalPotential::{}: x has {} rows, expected {}", where,
                                   x.rows(), cloth_.num_vertices()));
  }
}

void IncrementalPotential::apply_pins(Points& x) const {
  check_x(x, "apply_pins");
  const Points& targets = inputs_.pin_targets != nullptr ? *inputs_.pin_targets : *inputs_.x_curr;
  for (int v : cloth_.pinned) x.row(v) = targets.row(v);
}

double IncrementalPotential::value(const Points& x, EnergyTerms* terms) const {
  check_x(x, "value");
  const TermContext c{cloth_, params_, inputs_, inertia_target_, contacts_};
  double total = 0.0;
  for (int t = 0; t < kNumTerms; ++t) {
    const double e = term_energy(t, c, x, nullptr);
    if (terms != nullptr) (*terms)[t] = e;
    total += e;
  }
  return total;
}

double IncrementalPotential::gradient(const Points& x, Eigen::VectorXd& grad) const {
  check_x(x, "gradient");
  grad.setZero(3 * x.rows());
  const TermContext c{cloth_, params_, inputs_, inertia_target_, contacts_};
  double total = 0.0;
  for (int t = 0; t < kNumTerms; ++t) total += term_energy(t, c, x, &grad);
  return total;
}

double IncrementalPotential::hessian(const Points& x, Eigen::SparseMatrix<double>& hess,
                                     bool project_psd) const {
  check_x(x, "hessian");
  std::vector<Eigen::Triplet<double>> entries;
  for (int t = 0; t < kNumTerms; ++t) term_hessian(t, x, entries, project_psd);
  const Eigen::Index dofs = 3 * x.rows();
  hess.resize(dofs, dofs);
  hess.setFromTriplets(entries.begin(), entries.end());
  return value(x);
}

void IncrementalPotential::assemble_free_hessian(const Points& x, FreeHessianPattern& pattern,
                                                 bool project_psd, int threads) const {
  check_x(x, "assemble_free_hessian");
  if (pattern.cloth != &cloth_) {
    throw PhysicsError(
        "IncrementalPotential::assemble_free_hessian: the pattern was built for another cloth");
  }
  if (threads < 1) {
    throw PhysicsError(fmt::format(
        "IncrementalPotential::assemble_free_hessian: threads must be >= 1, got {}", threads));
  }
  const TermContext c{cloth_, params_, inputs_, inertia_target_, contacts_};
  const auto nnz = static_cast<size_t>(pattern.lower.nonZeros());
  const int faces = cloth_.num_faces();
  const int hinges = static_cast<int>(cloth_.hinges.size());
  // Element range [part/parts, (part+1)/parts) of the stretch and bend elements into `values`.
  const auto elements = [&](int part, int parts, double* values) {
    std::fill(values, values + nnz, 0.0);
    stretch_hessian(
        c, x, project_psd,
        [&](int f, const Mat9& h) {
          scatter<9>(&pattern.stretch_slots[81 * static_cast<size_t>(f)], h, values);
        },
        faces * part / parts, faces * (part + 1) / parts);
    bend_hessian(
        c, x, project_psd,
        [&](int i, const Mat12& h) {
          scatter<12>(&pattern.bend_slots[144 * static_cast<size_t>(i)], h, values);
        },
        hinges * part / parts, hinges * (part + 1) / parts);
  };
  double* values = pattern.lower.valuePtr();
  // Each helper thread sums its elements into its own buffer, added in a fixed order after the
  // join: no locking, and the result does not depend on timing.
  pattern.thread_values.resize(static_cast<size_t>(threads - 1));
  std::vector<std::thread> helpers;
  helpers.reserve(static_cast<size_t>(threads - 1));
  for (int t = 1; t < threads; ++t) {
    std::vector<double>& buffer = pattern.thread_values[static_cast<size_t>(t - 1)];
    buffer.resize(nnz);
    helpers.emplace_back(elements, t, threads, buffer.data());
  }
  elements(0, threads, values);
  for (int t : {kInertia, kCollision, kFriction}) {
    vertex_hessian(t, c, x, [&](int v, const Mat3& h) {
      scatter<3>(&pattern.vertex_slots[9 * static_cast<size_t>(v)], h, values);
    });
  }
  for (std::thread& helper : helpers) helper.join();
  for (const std::vector<double>& buffer : pattern.thread_values) {
    for (size_t k = 0; k < nnz; ++k) values[k] += buffer[k];
  }
}

double IncrementalPotential::term_value(int term, const Points& x) const {
  check_x(x, "term_value");
  const TermContext c{cloth_, params_, inputs_, inertia_target_, contacts_};
  return term_energy(term, c, x, nullptr);
}

void IncrementalPotential::term_gradient(int term, const Points& x, Eigen::VectorXd& grad) const {
  check_x(x, "term_gradient");
  if (grad.size() != 3 * x.rows()) grad.setZero(3 * x.rows());
  const TermContext c{cloth_, params_, inputs_, inertia_target_, contacts_};
  term_energy(term, c, x, &grad);
}

void IncrementalPotential::term_hessian(int term, const Points& x,
                                        std::vector<Eigen::Triplet<double>>& out,
                                        bool project_psd) const {
  check_x(x, "term_hessian");
  const TermContext c{cloth_, params_, inputs_, inertia_target_, contacts_};
  switch (term) {
    case kStretch:
      stretch_hessian(c, x, project_psd, [&](int f, const Mat9& h) {
        append_triplets<3>(&cloth_.faces(f, 0), h, out);
      });
      return;
    case kBend:
      bend_hessian(c, x, project_psd, [&](int i, const Mat12& h) {
        append_triplets<4>(cloth_.hinges[static_cast<size_t>(i)].data(), h, out);
      });
      return;
    default:
      term_name(term);  // throws when out of range
      vertex_hessian(term, c, x, [&](int v, const Mat3& h) { append_triplets<1>(&v, h, out); });
  }
}

}  // namespace hood_cloth
