// The exact implicit reference: Newton's method on the incremental potential.
#pragma once

#include <memory>
#include <string>

#include "hood_cloth/physics/potential.h"

namespace hood_cloth {

/// Sparse Cholesky back end of the Newton direction. Both analyse the (fixed) pattern once per
/// garment and refactorize every iteration; both reject a matrix that is not numerically positive
/// definite, which is how the exact Hessian is tested.
enum class NewtonLinearSolver {
  /// CHOLMOD's supernodal LL^T: dense BLAS kernels on the supernodes (the BLAS libcholmod links,
  /// OpenBLAS here), stops at the first non-positive pivot. About 3x faster than kSimplicialLDLT
  /// on a 2500-vertex garment, more on larger ones.
  kCholmod,
  /// Eigen's SimplicialLDLT (no BLAS); positive definite when every entry of D is > 0.
  kSimplicialLDLT,
};

struct NewtonOptions {
  int max_iterations = 50;
  double relative_tolerance = 1e-6;   ///< stop when |g| <= tol * |g_0| (free DOFs only)
  double absolute_tolerance = 1e-10;  ///< or |g| <= this (J/m)
  int max_line_search = 30;           ///< backtracking halvings
  double armijo = 1e-4;
  /// Try the exact Hessian first and use it whenever its factorization shows it positive definite
  /// (quadratic convergence near the optimum); otherwise, and always when false, use the
  /// element-wise PSD-projected one, whose convergence is only linear where the true Hessian of
  /// an element is indefinite (compressed or bent cloth).
  /// While the exact Hessian keeps failing (a folding phase can last tens of iterations) it is
  /// retried only after a wait of 1, 2, 4, then at most 8 iterations, since each failed attempt
  /// costs an assembly and part of a factorization; a success resets the wait.
  bool exact_hessian_first = true;
  NewtonLinearSolver linear_solver = NewtonLinearSolver::kCholmod;
  /// Threads of the Hessian assembly, the caller's included (see
  /// IncrementalPotential::assemble_free_hessian); 1: no thread is started.
  int threads = 1;
  /// Rounds of contact refresh after a solve (Simulator::step, solve_with_contact_refresh): each
  /// adds the contacts the solution has with body faces it was not held against
  /// (IncrementalPotential::add_contacts_at_next) and solves again from it; 0 keeps the method's
  /// contact set (the nearest face at t), which is what the trainer's loss and hood_eval use.
  int contact_rounds = 0;
  /// Throws PhysicsError naming `where` when a value is out of range (counts < 1, tolerances
  /// negative or non-finite, armijo outside (0, 1), contact_rounds < 0).
  void validate(const std::string& where) const;
};

struct NewtonReport {
  int iterations = 0;
  double initial_gradient_norm = 0, gradient_norm = 0;  ///< J/m, free DOFs
  bool converged = false;
  EnergyTerms energy;            ///< at the returned x
  double seconds = 0;            ///< wall time of solve()
  int line_search_failures = 0;  ///< iterations whose line search found no decrease (then stop)
  int projected_iterations = 0;  ///< iterations that used the PSD-projected Hessian
  int hessian_shifts = 0;        ///< factorizations that needed a diagonal shift
  int factorizations = 0;        ///< sparse Cholesky factorizations, failed ones included
  /// Potential values the line search computed (trial points), accepted ones included: one per
  /// iteration when every full step is taken, more where it backtracks.
  int line_search_trials = 0;
  int contact_rounds = 0;  ///< contact refresh rounds that added contacts and re-solved
  int contacts_added = 0;  ///< contacts those rounds added

  /// Adds `other`'s counters and seconds to this report's (iterations, failures, projected
  /// iterations, shifts, factorizations, line-search trials, seconds, contact rounds and
  /// contacts); the residuals, convergence and energy stay this report's.
  void add_counts(const NewtonReport& other);
};

/// Minimises the incremental potential over the free (non-pinned) vertices: Newton directions
/// from the exact Hessian where it is positive definite, else from the element-wise
/// PSD-projected one (sparse Cholesky, see NewtonLinearSolver: pattern analysed once per garment,
/// refactorized every iteration, diagonal shift on failure), backtracking Armijo line search on
/// the full potential. One instance per garment; it keeps its buffers between calls.
class NewtonSolver {
 public:
  /// Throws PhysicsError when `options` are invalid.
  explicit NewtonSolver(NewtonOptions options = {});
  ~NewtonSolver();
  NewtonSolver(NewtonSolver&&) noexcept;
  NewtonSolver& operator=(NewtonSolver&&) noexcept;
  NewtonSolver(const NewtonSolver&) = delete;
  NewtonSolver& operator=(const NewtonSolver&) = delete;

  /// `potential` must have been prepared with `inputs` (checked: same x_curr, x_prev, dt).
  /// `x` (N x 3, m) holds the initial guess on entry (pinned rows are overwritten by their
  /// targets; typically x_t + (x_t - x_{t-1})) and the solution on exit. It converges when the
  /// free gradient's norm is at most the largest of options().absolute_tolerance,
  /// options().relative_tolerance times its initial norm, and `tolerance_floor` (J/m: a re-solve
  /// started next to its optimum converges to the first solve's tolerance). Throws PhysicsError
  /// on an unprepared potential, mismatched inputs, a wrongly sized or non-finite `x`, a negative
  /// or non-finite tolerance_floor, or options made invalid through mutable_options().
  NewtonReport solve(const IncrementalPotential& potential, const StepInputs& inputs, Points& x,
                     double tolerance_floor = 0.0);
  const NewtonOptions& options() const { return options_; }
  NewtonOptions& mutable_options() { return options_; }

 private:
  struct Workspace;
  NewtonOptions options_;
  std::unique_ptr<Workspace> work_;
};

/// solver.solve(), then up to options().contact_rounds rounds of contact refresh against
/// `bvh_next` (the body at t+1, built on inputs.body.at_next; null or no body: none): each adds
/// the solution's missing contacts to `potential` and, when it added any, solves again from the
/// solution. The report sums the iterations, factorizations, line-search failures and seconds
/// of every solve and holds the last one's residual, convergence and energy. Throws what
/// NewtonSolver::solve and IncrementalPotential::add_contacts_at_next throw.
NewtonReport solve_with_contact_refresh(NewtonSolver& solver, IncrementalPotential& potential,
                                        const StepInputs& inputs, const TriangleBVH* bvh_next,
                                        Points& x);

}  // namespace hood_cloth
