// A line search of the incremental potential along the segment from coasting to a proposed step
// (the network's): the cheapest use of the energy the network was trained on, at inference.
#pragma once

#include <Eigen/Core>

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/potential.h"

namespace hood_cloth {

struct SegmentSearchOptions {
  double alpha_max = 2.0;  ///< largest step along the segment (1: the proposal itself)
  int max_halvings = 3;    ///< backtracking from the quadratic model's step when it rises
  /// Throws PhysicsError unless alpha_max >= 1 and 0 <= max_halvings <= 30.
  void validate() const;
};

struct SegmentSearchReport {
  double alpha = 1.0;            ///< chosen x = from + alpha (proposal - from)
  double start_energy = 0.0;     ///< E(from), J
  double proposal_energy = 0.0;  ///< E(proposal), J
  double energy = 0.0;           ///< E(result), J: at most min(start_energy, proposal_energy)
  int value_evaluations = 0;     ///< energy values, the gradient at `from` included
};

/// Minimises phi(alpha) = E(from + alpha (proposal - from)) over a few trials: alpha = 1, the
/// minimiser of the quadratic through phi(0), phi'(0) and phi(1) (clamped to (0, alpha_max]), then
/// up to max_halvings halvings of it while no trial is below phi(0). Keeps the lowest of the
/// trials and alpha = 0 (coasting), so E(result) <= min(E(from), E(proposal)): a step can never
/// end above both the coasting guess and the proposal. One gradient and at most 2 + max_halvings
/// values; its buffers are kept, so calls on one garment size allocate nothing.
class SegmentSearch {
 public:
  /// Throws PhysicsError when `options` are invalid.
  explicit SegmentSearch(SegmentSearchOptions options = {});
  /// `potential` prepared for the step; `from` (N x 3, m, world; pinned rows at their targets)
  /// the start, typically coasting x_t + (x_t - x_{t-1}); *x (N x 3) the proposal in, the result
  /// out (pinned rows stay what they were in both, when they agree). Non-finite proposals give
  /// alpha 0 (the start). Throws PhysicsError when the sizes disagree or `from` is not finite.
  SegmentSearchReport run(const IncrementalPotential& potential, const Points& from, Points* x);
  /// As run(), with E(from) (J) and its gradient (3N, vertex-major, J/m) already computed by
  /// the caller (counted in value_evaluations as one). Throws PhysicsError also when the
  /// gradient's size is not 3N.
  SegmentSearchReport run(const IncrementalPotential& potential, const Points& from,
                          double start_energy, const Eigen::VectorXd& gradient, Points* x);

 private:
  SegmentSearchOptions options_;
  Points direction_, trial_;
  Eigen::VectorXd gradient_;
};

}  // namespace hood_cloth
