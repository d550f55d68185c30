// hood_eval: a trained network against the exact implicit reference (Newton on the same
// incremental potential), on held-out motions and garments.
//
// One step, from states of the Newton rollout: r = (E(x) - E(x*)) / (E(x_inertial) - E(x*)),
// x* the Newton optimum of the step, x_inertial = 2 x_t - x_{t-1} (pins at their targets); r = 0
// is the optimum, r = 1 no better than coasting. Reported as median and 90th percentile, with
// the RMS distance to x* (mm) over the free vertices.
// Rollouts of `rollout_frames` frames from rest: frames with non-finite positions, share of
// vertex-frames inside the body, maximum edge strain, RMS distance to the Newton rollout after
// the compare frames, the largest share of vertices inside in one frame. Baselines: coasting, and
// Newton stopped after 1, 2, 3 and 5 iterations per step. Both measures also
// for "network_newton_K" (K from config.eval.refine_iterations): K Newton iterations started from
// the network's step instead of from coasting (the network as the reference solver's initial
// guess), and for "network_line_search": the network's step moved along the segment from
// coasting to the lowest potential of a few trials (physics/segment_search.h), and for
// "network_lifted": the network's step with the free vertices it leaves inside the body at t+1
// lifted out along the nearest face's normal (scene key solver.lift_out_of_body), and for
// "network_limited_lifted": the same with the edges' stretch first limited to
// config.eval.strain_limit (solver.strain_limit). One step only,
// "jacobi": one Jacobi iteration of the stretch, bending and gravity terms from coasting
// (physics/jacobi_step.h), the cheapest non-learned step.
#pragma once

#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/physics/blas_runtime.h"
#include "hood_cloth/train/train_config.h"

namespace hood_cloth {

/// One-step statistics of one method.
struct OneStepStats {
  std::string method;
  int samples = 0;
  double median_r = 0, p90_r = 0;
  double rms_mm = 0;  ///< RMS over samples and free vertices of |x - x*|, mm
  /// Median wall time of the method's step on these states, ms (the network: InferenceEngine,
  /// graph building included; Newton: the solve; coasting: 0).
  double median_ms = 0;
  /// Newton methods only (NaN otherwise): per step, the mean Newton iterations taken, sparse
  /// Cholesky factorizations (a failed exact-Hessian attempt included), iterations on the
  /// PSD-projected Hessian and line-search trial points: what makes one iteration dearer.
  double mean_iterations = std::numeric_limits<double>::quiet_NaN();
  double mean_factorizations = std::numeric_limits<double>::quiet_NaN();
  double mean_projected_iterations = std::numeric_limits<double>::quiet_NaN();
  double mean_line_search_trials = std::numeric_limits<double>::quiet_NaN();
  /// Per sample with a defined r, in frame order: r and the energy at stake of the step,
  /// E(x_inertial) - E(x*) (J).
  std::vector<double> sample_r, sample_gap_j;
};

/// One method's one-step r on one garment (every motion pooled), split at the median energy at
/// stake of that garment's steps: the steps near rest weigh as much in r as violent ones.
struct EnergySplit {
  std::string garment, method;
  double threshold_j = 0;  ///< the median E(x_inertial) - E(x*) of the garment's samples, J
  int low_samples = 0, high_samples = 0;       ///< samples below / at or above the threshold
  double low_median_r = 0, high_median_r = 0;  ///< NaN where a half has no sample
};

/// Rollout statistics of one method.
struct RolloutStats {
  std::string method;
  int frames = 0;
  int nonfinite_frames = 0;     ///< frames not reached because positions became non-finite
  double inside_share = 0;      ///< vertex-frames with negative signed distance to the body
  double max_inside_share = 0;  ///< the largest share of vertices inside the body in one frame
  double max_edge_strain = 0;   ///< max over frames and mesh edges of |l / l_rest - 1|
  std::vector<int> compare_frames;
  std::vector<double> rms_to_newton_mm;  ///< per compare frame (NaN when not reached)
  double seconds_per_frame = 0;
};

/// Everything measured for one garment on one motion.
struct EvalCase {
  std::string garment, motion;
  bool garment_held_out = false;
  std::vector<OneStepStats> one_step;
  std::vector<RolloutStats> rollouts;
};

struct EvalResult {
  std::string model_path;
  /// The BLAS the run's Newton steps and libtorch products ran on (OPENBLAS_NUM_THREADS as the
  /// caller set it): the rollouts depend on it (see blas_runtime.h).
  BlasRuntime blas;
  std::vector<EvalCase> cases;
};

/// Evaluates the model at `model_path` on every held-out motion for the garments of
/// config.eval (a garment not in config.garments counts as held out), with config.physics and
/// the garments' own materials. Progress goes to `log` when given. Throws ModelError /
/// SafetensorsError on an unreadable model, TrainError on unknown garments. `motions`: as
/// TrainingData's (empty: the procedural default motions); the held-out ones are evaluated.
EvalResult evaluate(const TrainConfig& config, const std::string& model_path, std::ostream* log,
                    std::vector<JointMotion> motions = {});

/// The one-step r of every garment and method split at the garment's median energy at stake
/// (coasting's samples, which every step with a defined r has, set the threshold). In the order
/// of the cases' garments, then of their methods.
std::vector<EnergySplit> energy_split(const EvalResult& result);

/// The result as JSON (NaN written as null), energy_split() included.
std::string eval_json(const EvalResult& result);
/// The result as a plain-text table, energy_split() at the end.
std::string eval_table(const EvalResult& result);
/// The one-step results as CSV (one row per garment, motion and method: median and p90 r, RMS
/// mm, median ms per step): the run-time / error trade-off, for plotting.
std::string eval_one_step_csv(const EvalResult& result);

}  // namespace hood_cloth
