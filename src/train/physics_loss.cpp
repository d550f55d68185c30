#include "hood_cloth/train/physics_loss.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

namespace hood_cloth {
namespace {

torch::Tensor index_tensor(const std::vector<std::int64_t>& v, std::int64_t cols) {
  if (v.empty()) {
    return cols == 1 ? torch::zeros({0}, torch::kInt64) : torch::zeros({0, cols}, torch::kInt64);
  }
  torch::Tensor t =
      torch::from_blob(const_cast<std::int64_t*>(v.data()),
                       {static_cast<std::int64_t>(v.size()) / cols, cols}, torch::kInt64)
          .clone();
  return cols == 1 ? t.reshape({-1}) : t;
}

torch::Tensor values_tensor(const std::vector<double>& v, std::vector<std::int64_t> shape,
                            torch::ScalarType dtype) {
  if (v.empty()) return torch::zeros(shape, torch::dtype(dtype));
  return torch::from_blob(const_cast<double*>(v.data()), shape, torch::kFloat64).clone().to(dtype);
}

// Row-wise dot product of [R, 3] tensors.
torch::Tensor rowdot(const torch::Tensor& a, const torch::Tensor& b) { return (a * b).sum(-1); }

}  // namespace

torch::Tensor points_tensor(const Points& p, torch::ScalarType dtype) {
  if (p.rows() == 0) return torch::zeros({0, 3}, torch::dtype(dtype));
  return torch::from_blob(const_cast<double*>(p.data()), {p.rows(), 3}, torch::kFloat64)
      .clone()
      .to(dtype);
}

Points tensor_points(const torch::Tensor& t) {
  const torch::Tensor d = t.detach().to(torch::kFloat64).contiguous();
  Points p(d.size(0), 3);
  if (d.numel() > 0) std::memcpy(p.data(), d.data_ptr<double>(), sizeof(double) * d.numel());
  return p;
}

ClothTensors ClothTensors::build(const ClothModel& cloth, const PhysicsParams& params,
                                 torch::ScalarType dtype) {
  ClothTensors c;
  const std::int64_t nf = cloth.num_faces();
  std::vector<std::int64_t> faces(cloth.faces.data(), cloth.faces.data() + 3 * nf);
  c.faces = index_tensor(faces, 3);
  std::vector<double> dm;
  dm.reserve(4 * nf);
  for (const Eigen::Matrix2d& m : cloth.dm_inverse) {
    dm.insert(dm.end(), {m(0, 0), m(0, 1), m(1, 0), m(1, 1)});
  }
  c.dm_inverse = values_tensor(dm, {nf, 2, 2}, dtype);
  std::vector<double> area(cloth.rest_area.data(), cloth.rest_area.data() + nf);
  for (double& a : area) a *= params.thickness;
  c.area_thickness = values_tensor(area, {nf}, dtype);
  c.mu = cloth.material.mu;
  c.lambda = cloth.material.lambda;
  std::vector<std::int64_t> hinges;
  for (const auto& h : cloth.hinges) hinges.insert(hinges.end(), h.begin(), h.end());
  const std::int64_t nh = static_cast<std::int64_t>(cloth.hinges.size());
  c.hinges = nh > 0 ? index_tensor(hinges, 4) : torch::zeros({0, 4}, torch::kInt64);
  c.hinge_weight = values_tensor(
      std::vector<double>(cloth.hinge_weight.data(), cloth.hinge_weight.data() + nh), {nh}, dtype);
  c.mass = values_tensor(
      std::vector<double>(cloth.mass.data(), cloth.mass.data() + cloth.num_vertices()),
      {cloth.num_vertices()}, dtype);
  return c;
}

StepTensors StepTensors::build(const IncrementalPotential& potential, torch::ScalarType dtype) {
  if (!potential.prepared()) {
    throw PhysicsError("StepTensors::build: the potential was not prepared");
  }
  const StepInputs& in = potential.inputs();
  StepTensors s;
  s.inertia_target = points_tensor(2.0 * (*in.x_curr) - (*in.x_prev), dtype);
  s.inv_dt2 = 1.0 / (in.dt * in.dt);
  const PhysicsParams& p = potential.params();
  std::vector<std::int64_t> cv, fv;
  std::vector<double> cp, cn, fn, fo, fs;
  for (const Contact& k : potential.contacts()) {
    cv.push_back(k.vertex);
    cp.insert(cp.end(), k.point_next.data(), k.point_next.data() + 3);
    cn.insert(cn.end(), k.normal_next.data(), k.normal_next.data() + 3);
    if (k.friction) {
      fv.push_back(k.vertex);
      fn.insert(fn.end(), k.normal_next.data(), k.normal_next.data() + 3);
      const Vec3 origin = in.x_curr->row(k.vertex).transpose() + (k.point_next - k.point_t);
      fo.insert(fo.end(), origin.data(), origin.data() + 3);
      fs.push_back(p.friction_mu * potential.cloth().mass[k.vertex] * p.gravity);
    }
  }
  const std::int64_t nc = static_cast<std::int64_t>(cv.size());
  const std::int64_t nk = static_cast<std::int64_t>(fv.size());
  s.contact_vertex = index_tensor(cv, 1);
  s.contact_point = values_tensor(cp, {nc, 3}, dtype);
  s.contact_normal = values_tensor(cn, {nc, 3}, dtype);
  s.friction_vertex = index_tensor(fv, 1);
  s.friction_normal = values_tensor(fn, {nk, 3}, dtype);
  s.friction_origin = values_tensor(fo, {nk, 3}, dtype);
  s.friction_scale = values_tensor(fs, {nk}, dtype);
  return s;
}

torch::Tensor LossTerms::total() const {
  torch::Tensor t = terms[0];
  for (size_t i = 1; i < terms.size(); ++i) t = t + terms[i];
  return t;
}

LossTerms physics_loss(const ClothTensors& c, const StepTensors& s, const PhysicsParams& p,
                       const torch::Tensor& x) {
  LossTerms out;
  // ---- stretch: StVK on the projected rest triangles ----
  {
    const torch::Tensor x0 = x.index_select(0, c.faces.select(1, 0));
    const torch::Tensor ds = torch::stack({x.index_select(0, c.faces.select(1, 1)) - x0,
                                           x.index_select(0, c.faces.select(1, 2)) - x0},
                                          2);                 // [F, 3, 2]
    const torch::Tensor f = torch::matmul(ds, c.dm_inverse);  // [F, 3, 2]
    const torch::Tensor g =
        0.5 * (torch::matmul(f.transpose(1, 2), f) - torch::eye(2, x.options()));  // [F, 2, 2]
    const torch::Tensor tr = g.diagonal(0, 1, 2).sum(-1);
    const torch::Tensor psi = c.mu * g.pow(2).sum({1, 2}) + 0.5 * c.lambda * tr * tr;
    out.terms[IncrementalPotential::kStretch] = (c.area_thickness * psi).sum();
  }
  // ---- bending: weight * l^2 * theta^2 / 2 per hinge ----
  {
    const torch::Tensor x0 = x.index_select(0, c.hinges.select(1, 0));
    const torch::Tensor x1 = x.index_select(0, c.hinges.select(1, 1));
    const torch::Tensor x2 = x.index_select(0, c.hinges.select(1, 2));
    const torch::Tensor x3 = x.index_select(0, c.hinges.select(1, 3));
    const torch::Tensor e0 = x1 - x0, e1 = x2 - x0, e2 = x3 - x0, e3 = x2 - x1, e4 = x3 - x1;
    const torch::Tensor na = torch::cross(e0, e1, 1), nb = torch::cross(e2, e0, 1);
    const torch::Tensor l0sq = rowdot(e0, e0);
    // The same regularity test as the Eigen kernel; irregular hinges keep their angle in the
    // value but pass no gradient (their derivatives are zero there).
    torch::Tensor regular;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor aa = na.norm(2, 1), ab = nb.norm(2, 1), l0 = l0sq.sqrt();
      const torch::Tensor max_a = torch::max(torch::max(l0, e1.norm(2, 1)), e3.norm(2, 1));
      const torch::Tensor max_b = torch::max(torch::max(l0, e2.norm(2, 1)), e4.norm(2, 1));
      regular = (l0 > 0) & (aa > 1e-8 * max_a * max_a) & (ab > 1e-8 * max_b * max_b);
    }
    const torch::Tensor safe_l0 = torch::where(l0sq > 0, l0sq, torch::ones_like(l0sq)).sqrt();
    const torch::Tensor sine = torch::where(l0sq > 0, rowdot(e0, torch::cross(na, nb, 1)) / safe_l0,
                                            torch::zeros_like(l0sq));
    const torch::Tensor cosine = rowdot(na, nb);
    const torch::Tensor theta_value = torch::atan2(sine, cosine).detach();
    // atan2 on placeholders (0, 1) where irregular, so its backward never divides 0 by 0.
    const torch::Tensor theta =
        torch::where(regular,
                     torch::atan2(torch::where(regular, sine, torch::zeros_like(sine)),
                                  torch::where(regular, cosine, torch::ones_like(cosine))),
                     theta_value);
    out.terms[IncrementalPotential::kBend] = (0.5 * c.hinge_weight * l0sq * theta * theta).sum();
  }
  // ---- gravity (z up) and inertia ----
  out.terms[IncrementalPotential::kGravity] = p.gravity * (c.mass * x.select(1, 2)).sum();
  out.terms[IncrementalPotential::kInertia] =
      0.5 * s.inv_dt2 * (c.mass * (x - s.inertia_target).pow(2).sum(1)).sum();
  // ---- collision: cubic penalty against the contact planes at t+1 ----
  {
    const torch::Tensor xv = x.index_select(0, s.contact_vertex);
    const torch::Tensor depth = p.collision_eps - rowdot(s.contact_normal, xv - s.contact_point);
    out.terms[IncrementalPotential::kCollision] =
        p.collision_weight * torch::clamp_min(depth, 0.0).pow(3).sum();
  }
  // ---- friction: smoothed norm of the tangential slip ----
  {
    const torch::Tensor slip = x.index_select(0, s.friction_vertex) - s.friction_origin;
    const torch::Tensor st =
        slip - s.friction_normal * rowdot(s.friction_normal, slip).unsqueeze(1);
    const double delta = p.friction_smoothing;
    const torch::Tensor r = (rowdot(st, st) + delta * delta).sqrt();
    out.terms[IncrementalPotential::kFriction] = (s.friction_scale * (r - delta)).sum();
  }
  return out;
}

}  // namespace hood_cloth
