// The incremental potential of one implicit Euler step, term by term, with value, gradient and
// (PSD-projected) sparse Hessian, in double precision. Method doc, section 4.
#pragma once

#include <Eigen/Sparse>

#include "hood_cloth/physics/cloth.h"
#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {

/// The body at the two ends of a step: same topology, positions at t and t+1 (world, m).
struct BodyFrames {
  const Points* at_t = nullptr;       ///< may be null: no body
  const Points* at_next = nullptr;
  const Triangles* faces = nullptr;
  const TriangleBVH* bvh_at_t = nullptr;  ///< built/refitted on *at_t by the caller
};

/// Everything one step needs besides the unknown next positions.
struct StepInputs {
  const Points* x_prev = nullptr;   ///< garment at t-1 (m)
  const Points* x_curr = nullptr;   ///< garment at t (m)
  BodyFrames body;
  const Points* pin_targets = nullptr;  ///< N x 3 (only pinned rows read); null: pins stay at x_curr
  double dt = 1.0 / 30.0;           ///< s
};

/// Energy of each term at one configuration (J).
struct EnergyTerms {
  double stretch = 0, bend = 0, gravity = 0, inertia = 0, collision = 0, friction = 0;
  double total() const { return stretch + bend + gravity + inertia + collision + friction; }
};

/// Contact of one garment vertex with the body, found at time t and frozen for the step.
struct Contact {
  int vertex = -1;
  int face = -1;
  Vec3 barycentric;         ///< of the closest point at t, reused at t+1
  bool friction = false;    ///< within friction_radius at t
};

/// L(x) = E_stretch + E_bend + E_gravity + E_inertia + E_collision + E_friction for x = x_{t+1}.
/// prepare() freezes the contacts of the step (nearest body face of each garment vertex at t);
/// value/gradient/hessian then evaluate at any x (N x 3). Not thread-safe per instance.
class IncrementalPotential {
 public:
  IncrementalPotential(const ClothModel& cloth, const PhysicsParams& params);

  /// Sets the step's inputs and finds the contacts. Throws Error on mismatched sizes.
  void prepare(const StepInputs& inputs);

  /// Value (J); per-term breakdown into `terms` when given.
  double value(const Points& x, EnergyTerms* terms = nullptr) const;
  /// Value and gradient (3N, vertex-major x0,y0,z0,x1,...), J and J/m.
  double gradient(const Points& x, Eigen::VectorXd& grad) const;
  /// Sparse 3N x 3N Hessian; `project_psd` projects each element's block to be positive
  /// semi-definite (for Newton). Returns the value.
  double hessian(const Points& x, Eigen::SparseMatrix<double>& hess, bool project_psd) const;

  /// The per-term functions, for tests (finite differences) and the trainer's cross-test.
  double term_value(int term, const Points& x) const;
  void term_gradient(int term, const Points& x, Eigen::VectorXd& grad) const;  ///< adds into grad
  void term_hessian(int term, const Points& x, std::vector<Eigen::Triplet<double>>& out,
                    bool project_psd) const;  ///< appends
  static constexpr int kNumTerms = 6;  ///< 0 stretch, 1 bend, 2 gravity, 3 inertia, 4 collision,
                                       ///< 5 friction

  const std::vector<Contact>& contacts() const { return contacts_; }
  const ClothModel& cloth() const { return cloth_; }
  const PhysicsParams& params() const { return params_; }
  PhysicsParams& mutable_params() { return params_; }

 private:
  const ClothModel& cloth_;
  PhysicsParams params_;
  StepInputs inputs_;
  std::vector<Contact> contacts_;
};

}  // namespace hood_cloth
