#include "hood_cloth/physics/newton.h"

#include <fmt/format.h>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "hood_cloth/physics/blas_runtime.h"

namespace hood_cloth {

void NewtonOptions::validate(const std::string& where) const {
  if (max_iterations < 1) {
    throw PhysicsError(
        fmt::format("{}: max_iterations must be >= 1, got {}", where, max_iterations));
  }
  if (max_line_search < 1) {
    throw PhysicsError(
        fmt::format("{}: max_line_search must be >= 1, got {}", where, max_line_search));
  }
  if (!std::isfinite(relative_tolerance) || relative_tolerance < 0.0) {
    throw PhysicsError(fmt::format("{}: relative_tolerance must be finite and >= 0, got {}", where,
                                   relative_tolerance));
  }
  if (!std::isfinite(absolute_tolerance) || absolute_tolerance < 0.0) {
    throw PhysicsError(fmt::format("{}: absolute_tolerance must be finite and >= 0 J/m, got {}",
                                   where, absolute_tolerance));
  }
  if (!(armijo > 0.0 && armijo < 1.0)) {
    throw PhysicsError(fmt::format("{}: armijo must be in (0, 1), got {}", where, armijo));
  }
  if (linear_solver != NewtonLinearSolver::kCholmod &&
      linear_solver != NewtonLinearSolver::kSimplicialLDLT) {
    throw PhysicsError(
        fmt::format("{}: unknown linear_solver {}", where, static_cast<int>(linear_solver)));
  }
  if (threads < 1) {
    throw PhysicsError(fmt::format("{}: threads must be >= 1, got {}", where, threads));
  }
  if (contact_rounds < 0) {
    throw PhysicsError(
        fmt::format("{}: contact_rounds must be >= 0, got {}", where, contact_rounds));
  }
}

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Longest wait (iterations) between two exact-Hessian attempts while they keep failing.
constexpr int kMaxExactWait = 8;

}  // namespace

struct NewtonSolver::Workspace {
  // The garment (and back end) the pattern and the symbolic factorization belong to.
  const ClothModel* cloth = nullptr;
  int num_vertices = -1, num_faces = -1;
  size_t num_hinges = 0;
  std::vector<int> pinned;
  NewtonLinearSolver kind = NewtonLinearSolver::kCholmod;

  FreeHessianPattern pattern;
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> ldlt;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;
  Eigen::VectorXd grad, grad_free, step, trial_grad, trial_grad_free;
  Points trial;

  Workspace() {
    // "Not positive definite" is an expected outcome (the exact-Hessian test), not something to
    // print; real failures are reported through cholmod().status, checked after each call.
    llt.cholmod().print = 0;
  }

  bool matches(const ClothModel& c, NewtonLinearSolver k) const {
    return kind == k && cloth == &c && num_vertices == c.num_vertices() &&
           num_faces == c.num_faces() && num_hinges == c.hinges.size() && pinned == c.pinned;
  }
  void bind(const ClothModel& c, NewtonLinearSolver k) {
    cloth = nullptr;  // until the analysis below has succeeded
    pattern = FreeHessianPattern::build(c);
    // Once per garment: the pattern never changes. Without free DOFs there is nothing to factor
    // (the gradient is empty, so solve() returns before any factorization).
    if (pattern.num_free > 0 && k == NewtonLinearSolver::kCholmod) {
      llt.analyzePattern(pattern.lower);
      check_cholmod("analysing the Hessian pattern");
    } else if (pattern.num_free > 0) {
      ldlt.analyzePattern(pattern.lower);
    }
    const Eigen::Index dofs = 3 * pattern.num_free;
    grad_free.resize(dofs);
    step.resize(dofs);
    trial_grad_free.resize(dofs);
    kind = k;
    cloth = &c;
    num_vertices = c.num_vertices();
    num_faces = c.num_faces();
    num_hinges = c.hinges.size();
    pinned = c.pinned;
  }
  // CHOLMOD's status is negative on real errors (out of memory, invalid input); positive values
  // are warnings, "not positive definite" among them.
  void check_cholmod(const char* what) {
    const int status = llt.cholmod().status;
    if (status < 0) {
      throw PhysicsError(
          fmt::format("NewtonSolver::solve: CHOLMOD failed {} ({} free DOFs): "
                      "status {}",
                      what, pattern.lower.rows(), status));
    }
  }
  // Factorizes pattern.lower; whether it is numerically positive definite.
  bool factorize(NewtonReport& report) {
    ++report.factorizations;
    if (kind == NewtonLinearSolver::kCholmod) {
      llt.factorize(pattern.lower);
      check_cholmod("factorizing the Hessian");
      return llt.info() == Eigen::Success;
    }
    // L D L^T with all D > 0 is positive definite (Sylvester's law of inertia).
    ldlt.factorize(pattern.lower);
    return ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all();
  }
  // step = -H^-1 grad_free with the last factorization.
  void solve_step() {
    if (kind == NewtonLinearSolver::kCholmod) {
      step = llt.solve(grad_free);
      check_cholmod("solving with the factorization");
    } else {
      step = ldlt.solve(grad_free);
    }
    step = -step;
  }
  // Free-DOF part of a full 3N gradient.
  void gather(const Eigen::VectorXd& full, Eigen::VectorXd& free) const {
    for (size_t v = 0; v < pattern.free_index.size(); ++v) {
      const int r = pattern.free_index[v];
      if (r >= 0) free.segment<3>(3 * r) = full.segment<3>(3 * static_cast<Eigen::Index>(v));
    }
  }
};

NewtonSolver::NewtonSolver(NewtonOptions options)
    : options_(options), work_(std::make_unique<Workspace>()) {
  options_.validate("NewtonSolver");
}

NewtonSolver::~NewtonSolver() = default;
NewtonSolver::NewtonSolver(NewtonSolver&&) noexcept = default;
NewtonSolver& NewtonSolver::operator=(NewtonSolver&&) noexcept = default;

NewtonReport NewtonSolver::solve(const IncrementalPotential& potential, const StepInputs& inputs,
                                 Points& x, double tolerance_floor) {
  constexpr const char* kWhere = "NewtonSolver::solve";
  const auto start = std::chrono::steady_clock::now();
  options_.validate(kWhere);
  if (!std::isfinite(tolerance_floor) || tolerance_floor < 0.0) {
    throw PhysicsError(fmt::format("{}: tolerance_floor must be finite and >= 0 J/m, got {}",
                                   kWhere, tolerance_floor));
  }
  const StepInputs& prepared = potential.inputs();
  if (!potential.prepared() || prepared.x_curr != inputs.x_curr ||
      prepared.x_prev != inputs.x_prev || prepared.dt != inputs.dt ||
      prepared.pin_targets != inputs.pin_targets || prepared.body.at_t != inputs.body.at_t ||
      prepared.body.at_next != inputs.body.at_next) {
    throw PhysicsError(fmt::format(
        "{}: the potential was not prepared with these inputs; call prepare(inputs) first",
        kWhere));
  }
  const ClothModel& cloth = potential.cloth();
  if (x.rows() != cloth.num_vertices()) {
    throw PhysicsError(
        fmt::format("{}: x has {} rows, expected {}", kWhere, x.rows(), cloth.num_vertices()));
  }
  potential.apply_pins(x);
  if (!x.allFinite()) {
    throw PhysicsError(fmt::format("{}: the initial guess x is not finite", kWhere));
  }

  // CHOLMOD's OpenMP regions are pure overhead at a garment's size (blas_runtime.h).
  const SerialOpenMPScope serial_openmp;
  if (!work_) work_ = std::make_unique<Workspace>();  // a moved-from solver
  Workspace& w = *work_;
  if (!w.matches(cloth, options_.linear_solver)) w.bind(cloth, options_.linear_solver);
  FreeHessianPattern& pattern = w.pattern;
  const int n = cloth.num_vertices();
  const int threads = options_.threads;

  NewtonReport report;
  double f = potential.gradient(x, w.grad);
  w.gather(w.grad, w.grad_free);
  double gnorm = w.grad_free.norm();
  report.initial_gradient_norm = gnorm;
  const double tolerance =
      std::max({options_.absolute_tolerance, options_.relative_tolerance * gnorm, tolerance_floor});
  // Rounding level of the energy sum: close to the optimum the decrease of a good step can fall
  // below it, and there a step that lowers |g| is accepted instead.
  EnergyTerms terms;
  potential.value(x, &terms);
  double magnitude = 0.0;
  for (int t = 0; t < IncrementalPotential::kNumTerms; ++t) magnitude += std::abs(terms[t]);
  const double noise = 1e-13 * magnitude;

  // Iterations left before the exact Hessian is tried again, and the wait after the next failure.
  int exact_wait = 0, exact_backoff = 0;
  for (;;) {
    if (gnorm <= tolerance) {
      report.converged = true;
      break;
    }
    if (report.iterations >= options_.max_iterations) break;

    // Newton direction. The exact Hessian when positive definite; else the PSD-projected one,
    // which inertia makes positive definite for every free vertex, so the shift is only a
    // safeguard (rounding, extreme parameters).
    bool factored = false;
    if (options_.exact_hessian_first && exact_wait == 0) {
      potential.assemble_free_hessian(x, pattern, /*project_psd=*/false, threads);
      factored = w.factorize(report);
      exact_backoff = factored ? 0 : std::min(std::max(1, 2 * exact_backoff), kMaxExactWait);
      exact_wait = exact_backoff;
    } else if (exact_wait > 0) {
      --exact_wait;
    }
    if (!factored) {
      ++report.projected_iterations;
      potential.assemble_free_hessian(x, pattern, /*project_psd=*/true, threads);
      factored = w.factorize(report);
    }
    if (!factored) {
      double max_diag = 0.0;
      for (int s : pattern.diagonal_slots) {
        max_diag = std::max(max_diag, std::abs(pattern.lower.valuePtr()[s]));
      }
      double shift = std::max(1e-12 * max_diag, 1e-300), applied = 0.0;
      for (int attempt = 0; attempt < 40 && !factored; ++attempt, shift *= 10.0) {
        for (int s : pattern.diagonal_slots) pattern.lower.valuePtr()[s] += shift - applied;
        applied = shift;
        factored = w.factorize(report);
      }
      ++report.hessian_shifts;
    }
    double slope = 0.0;
    if (factored) {
      w.solve_step();
      slope = w.grad_free.dot(w.step);
    }
    if (!factored || !w.step.allFinite() || !(slope < 0.0)) {
      w.step = -w.grad_free;  // steepest descent as the last resort
      slope = -gnorm * gnorm;
    }

    // Backtracking line search (Armijo) on the full potential.
    double alpha = 1.0, f_trial = f;
    bool accepted = false, have_trial_grad = false;
    for (int ls = 0; ls < options_.max_line_search && !accepted; ++ls, alpha *= 0.5) {
      w.trial = x;
      for (int v = 0; v < n; ++v) {
        const int r = pattern.free_index[v];
        if (r >= 0) w.trial.row(v) += alpha * w.step.segment<3>(3 * r).transpose();
      }
      f_trial = potential.value(w.trial);
      ++report.line_search_trials;
      if (!std::isfinite(f_trial)) continue;
      if (f_trial <= f + options_.armijo * alpha * slope) {
        accepted = true;
      } else if (-alpha * slope <= noise && f_trial <= f + noise) {
        potential.gradient(w.trial, w.trial_grad);
        w.gather(w.trial_grad, w.trial_grad_free);
        if (w.trial_grad_free.norm() < gnorm) accepted = have_trial_grad = true;
      }
    }
    if (!accepted) {
      ++report.line_search_failures;
      break;
    }
    x.swap(w.trial);
    ++report.iterations;
    if (have_trial_grad) {
      w.grad.swap(w.trial_grad);
      w.grad_free.swap(w.trial_grad_free);
      f = f_trial;
    } else {
      f = potential.gradient(x, w.grad);
      w.gather(w.grad, w.grad_free);
    }
    gnorm = w.grad_free.norm();
  }

  report.gradient_norm = gnorm;
  potential.value(x, &report.energy);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

void NewtonReport::add_counts(const NewtonReport& other) {
  iterations += other.iterations;
  line_search_failures += other.line_search_failures;
  projected_iterations += other.projected_iterations;
  hessian_shifts += other.hessian_shifts;
  factorizations += other.factorizations;
  line_search_trials += other.line_search_trials;
  seconds += other.seconds;
  contact_rounds += other.contact_rounds;
  contacts_added += other.contacts_added;
}

NewtonReport solve_with_contact_refresh(NewtonSolver& solver, IncrementalPotential& potential,
                                        const StepInputs& inputs, const TriangleBVH* bvh_next,
                                        Points& x) {
  NewtonReport total = solver.solve(potential, inputs, x);
  if (bvh_next == nullptr || inputs.body.at_t == nullptr) return total;
  // A re-solve starts next to its optimum, so its own initial gradient (the new contacts' push)
  // is small: it converges to the first solve's tolerance, not to a fraction of that push.
  const double first_tolerance = solver.options().relative_tolerance * total.initial_gradient_norm;
  for (int round = 0; round < solver.options().contact_rounds; ++round) {
    const int added = potential.add_contacts_at_next(x, *bvh_next);
    if (added == 0) break;
    const NewtonReport again = solver.solve(potential, inputs, x, first_tolerance);
    total.add_counts(again);
    total.gradient_norm = again.gradient_norm;
    total.converged = again.converged;
    total.energy = again.energy;
    ++total.contact_rounds;
    total.contacts_added += added;
  }
  return total;
}

}  // namespace hood_cloth
