// The training loss: the incremental potential of one implicit step, a second implementation in
// libtorch of exactly the definitions of physics/potential.h (value per term, gradient by
// autograd), pinned to it by a cross-test. Works in float32 (training) or float64 (tests).
#pragma once

#include <torch/torch.h>

#include <array>

#include "hood_cloth/physics/potential.h"

namespace hood_cloth {

/// The per-garment constants of the potential (a ClothModel) as tensors.
struct ClothTensors {
  torch::Tensor faces;           ///< [F, 3] int64
  torch::Tensor dm_inverse;      ///< [F, 2, 2]
  torch::Tensor area_thickness;  ///< [F], rest area times thickness (m^3)
  double mu = 0, lambda = 0;     ///< Pa
  torch::Tensor hinges;          ///< [H, 4] int64 (x0, x1 edge; x2, x3 opposite)
  torch::Tensor hinge_weight;    ///< [H], k_bend / (4 (A0 + A1))
  torch::Tensor mass;            ///< [N], kg
  /// Copies `cloth` with floating-point tensors of `dtype`.
  static ClothTensors build(const ClothModel& cloth, const PhysicsParams& params,
                            torch::ScalarType dtype);
};

/// The per-step constants of a prepared potential: inertia target, frozen contacts.
struct StepTensors {
  torch::Tensor inertia_target;   ///< [N, 3], 2 x_t - x_{t-1}
  double inv_dt2 = 0;             ///< 1 / dt^2
  torch::Tensor contact_vertex;   ///< [C] int64
  torch::Tensor contact_point;    ///< [C, 3], c_{t+1}
  torch::Tensor contact_normal;   ///< [C, 3], n at t+1
  torch::Tensor friction_vertex;  ///< [K] int64, contacts with friction
  torch::Tensor friction_normal;  ///< [K, 3]
  torch::Tensor friction_origin;  ///< [K, 3], x_t + (c_{t+1} - c_t): slip = x - origin
  torch::Tensor friction_scale;   ///< [K], mu_k m g
  /// Copies the step state of `potential` (prepare() must have been called). Throws
  /// PhysicsError when it was not.
  static StepTensors build(const IncrementalPotential& potential, torch::ScalarType dtype);
};

/// The six terms (IncrementalPotential::Term order), each a scalar tensor (J).
struct LossTerms {
  std::array<torch::Tensor, IncrementalPotential::kNumTerms> terms;
  /// The sum of the terms (J), the training loss of one garment.
  torch::Tensor total() const;
};

/// The potential at x = x_{t+1} ([N, 3], dtype of the tensors), term by term, differentiable in
/// x. `params` supplies thickness-independent constants (gravity, collision_eps and
/// collision_weight, friction_smoothing); collision_weight is read here, so a ramp takes effect
/// at once. Definitions: physics/potential.h, including its treatment of degenerate hinges
/// (their angle enters the value, but not the gradient).
LossTerms physics_loss(const ClothTensors& cloth, const StepTensors& step,
                       const PhysicsParams& params, const torch::Tensor& x);

/// A [rows, 3] tensor of `dtype` from N x 3 points.
torch::Tensor points_tensor(const Points& p, torch::ScalarType dtype);
/// N x 3 points (double) from a [N, 3] tensor of any floating dtype.
Points tensor_points(const torch::Tensor& t);

}  // namespace hood_cloth
