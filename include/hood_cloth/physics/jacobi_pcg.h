// A smoother of a proposed step (the network's), or a cheap solver from coasting: a few
// iterations of nonlinear conjugate gradients on the incremental potential, preconditioned by a
// per-vertex stiffness bound (Jacobi), each begun by a rigid translation of the free vertices
// (the mode no element resists, which only inertia and contact restore) and every move ended by
// the segment search. The preconditioned steps remove the stiff, high-frequency part of a
// proposal's error (neighbouring vertices moved apart), the translation its drift. A few
// gradients' cost per iteration: no assembly, no factorization.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/physics/segment_search.h"

namespace hood_cloth {

struct JacobiPcgOptions {
  int iterations = 3;       ///< iterations per run (1 - 100)
  bool translation = true;  ///< begin each iteration with the rigid translation step
  /// Polak-Ribiere+ conjugate directions; false: preconditioned steepest descent.
  bool conjugate = true;
  /// Largest step along a direction, in units of it (the stiffness bound overestimates, so the
  /// best step is often beyond 1); >= 1.
  double alpha_max = 4.0;
  /// Throws PhysicsError naming the value out of range.
  void validate() const;
};

struct JacobiPcgReport {
  int iterations = 0;         ///< iterations run
  double start_energy = 0.0;  ///< E of the start, J
  double energy = 0.0;        ///< E of the result, J (<= start_energy)
  int gradient_evaluations = 0;
  int value_evaluations = 0;  ///< energy values of the segment searches
};

class JacobiPcg {
 public:
  /// Throws PhysicsError when `options` are invalid.
  explicit JacobiPcg(JacobiPcgOptions options = {});

  /// From *x (N x 3, m, world; pinned rows at their targets, kept), options.iterations times,
  /// with g the potential's gradient at the current point:
  ///  - translation: every free vertex moved by t = -(sum g_v) dt^2 / (sum m_v), the Newton step
  ///    of the inertia term in the 3 translation DOFs, then searched;
  ///  - preconditioned: z_v = g_v / d_v, d_v = m_v / dt^2 + thickness (2 mu + lambda) c_v
  ///    (J/m^2: the inertia term's and the rest StVK stiffness bound's diagonal, jacobi_step.h;
  ///    c = `coefficients`, N, jacobi_stiffness_coefficients of the garment's rest shape); the
  ///    direction -z + beta p_prev (beta Polak-Ribiere+ over the preconditioned gradients, kept
  ///    across the translation steps; 0 in the first iteration and with conjugate off), then
  ///    searched.
  /// Each search (segment_search.h) keeps the energy from rising; the run stops early when an
  /// iteration lowers it by less than 1e-12 of its magnitude. Masses, material, thickness and dt
  /// are the potential's, which must be prepared. A non-finite *x is returned as it is. Buffers
  /// are kept: calls on one garment size allocate nothing. Throws PhysicsError when the sizes
  /// disagree.
  JacobiPcgReport run(const IncrementalPotential& potential, const Eigen::VectorXd& coefficients,
                      Points* x);

  const JacobiPcgOptions& options() const { return options_; }

 private:
  // One searched move along direction_ (free rows set, pinned rows zero) from *x; updates
  // *energy, gradient_ (at the new point) and the report's counts.
  void search_along(const IncrementalPotential& potential, double* energy, Points* x,
                    JacobiPcgReport* report);

  JacobiPcgOptions options_;
  SegmentSearch search_;
  std::vector<char> free_;
  Points start_, direction_, previous_direction_;
  Eigen::VectorXd gradient_, diagonal_, preconditioned_;
};

}  // namespace hood_cloth
