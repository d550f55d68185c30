// The exact implicit reference: Newton's method on the incremental potential.
#pragma once

#include "hood_cloth/physics/potential.h"

namespace hood_cloth {

struct NewtonOptions {
  int max_iterations = 50;
  double relative_tolerance = 1e-6;  ///< stop when |g| <= tol * |g_0| (free DOFs only)
  double absolute_tolerance = 1e-10; ///< or |g| <= this (J/m)
  int max_line_search = 30;          ///< backtracking halvings
  double armijo = 1e-4;
  void validate(const std::string& where) const;
};

struct NewtonReport {
  int iterations = 0;
  double initial_gradient_norm = 0, gradient_norm = 0;  ///< J/m, free DOFs
  bool converged = false;
  EnergyTerms energy;        ///< at the returned x
  double seconds = 0;        ///< wall time of solve()
};

/// Minimises potential over the free (non-pinned) vertices. `x` holds the initial guess on entry
/// (pinned rows are overwritten by their targets) and the solution on exit. The solver keeps its
/// buffers between calls; one instance per garment.
class NewtonSolver {
 public:
  explicit NewtonSolver(NewtonOptions options = {});
  NewtonReport solve(const IncrementalPotential& potential, const StepInputs& inputs, Points& x);
  const NewtonOptions& options() const { return options_; }
  NewtonOptions& mutable_options() { return options_; }

 private:
  NewtonOptions options_;
};

}  // namespace hood_cloth
