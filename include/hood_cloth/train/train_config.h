// The training (and evaluation) configuration of hood_train / hood_eval, read from YAML
// (config/train/default.yaml documents every key). Method doc section 5.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hood_cloth/model/network_config.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth {

/// Thrown for an unusable training configuration or training input; what() names the file, the
/// key and the reason.
class TrainError : public Error {
 public:
  using Error::Error;
};

/// Rollout curriculum: 1 step at first, one more every `increase_every` iterations, at most
/// `max_steps` (HOOD: 5000, 5). Each step of a rollout gets its own optimiser update.
struct RolloutSchedule {
  std::int64_t increase_every = 5000;
  int max_steps = 5;
  /// Rollout length at iteration `iteration` (0-based).
  int steps_at(std::int64_t iteration) const;
};

/// Collision weight ramp: `start` until `ramp_start`, then linear to `max` over
/// `ramp_iterations` iterations (HOOD: 5e3 -> 5e5 from 50k over 100k), J/m^3.
struct CollisionRamp {
  double start = 5e3, max = 5e5;
  std::int64_t ramp_start = 50000, ramp_iterations = 100000;
  /// Weight at iteration `iteration`.
  double weight_at(std::int64_t iteration) const;
};

/// What hood_eval measures.
struct EvalConfig {
  /// Garments evaluated (the held-out garment first by convention).
  std::vector<std::string> garments{"cape", "skirt"};
  /// Frames of each rollout (from the motion's first frame, at rest).
  int rollout_frames = 300;
  /// Frames at which the rollouts are compared with the Newton rollout (RMS distance).
  std::vector<int> compare_frames{1, 10, 30};
  /// One-step samples per (garment, motion): states of the Newton rollout, evenly spaced.
  int one_step_samples = 20;
  /// Newton iterations started from the network's step ("network_newton_K", one-step and
  /// rollout): the network as the reference solver's initial guess, as the scene key
  /// solver.refine_iterations runs it. Each in [1, 100], no repeats; empty: none.
  std::vector<int> refine_iterations{1};
  /// When > 0, the rollouts also run each network_newton_K with up to this many rounds of
  /// contact refresh after its iterations ("network_newton_K_refresh", as the scene key
  /// solver.refine_contact_rounds runs it; NewtonOptions::contact_rounds). Its one-step figures
  /// are network_newton_K's (r is measured on the method's potential, the contacts at t). In
  /// [0, 100].
  int refine_contact_rounds = 0;
  /// Iterations of the Jacobi-preconditioned conjugate gradients (physics/jacobi_pcg.h) run from
  /// the network's line-searched step ("network_ls_pcg_K", as the scene keys solver.line_search
  /// and solver.smoothing_iterations run it) and, as the control, from coasting ("pcg_K"):
  /// one-step and rollout. Each in [1, 100], no repeats; empty: none.
  std::vector<int> smoothing_iterations{3, 10};
  /// Held-out motions evaluated, by name; empty: all of them. An unknown name is an error.
  std::vector<std::string> motions;
  /// The edge stretch bound of "network_limited_lifted" (the network's step with
  /// solver.strain_limit at this and solver.lift_out_of_body): the physics acceptance's bar.
  /// In (0, 10].
  double strain_limit = 0.2;
};

/// Everything hood_train reads.
struct TrainConfig {
  std::string path;  ///< the file it was read from ("" when parsed from text)

  NetworkConfig network;  ///< its material_range is also the sampling range
  PhysicsParams physics;  ///< collision_weight is replaced by the ramp

  // ---- data ----
  /// Garments trained on (names from assets::make_default_garments()).
  std::vector<std::string> garments{"skirt", "tube_top", "towel"};
  /// Body-motion bags (sensor_msgs/JointState + /tf root, as hood_make_scene and hood_bvh_to_bag
  /// write them; package:// URIs or paths relative to the config file) trained on and held out
  /// for hood_eval. Both empty: the procedural motions of assets::make_default_motions(). The
  /// tools read them (ros/training_motions.h) and pass them in TrainOptions / evaluate().
  std::vector<std::string> train_motions, held_out_motions;
  double noise = 3e-3;           ///< m, std of the Gaussian noise on initial positions
  double dt = 1.0 / 30.0;        ///< s, regular time step (one motion frame)
  double settle_dt = 1.0 / 3.0;  ///< s, time step of a sequence's first (settling) step
  /// The probability that a sequence starts with a settling step (static body, zero velocity,
  /// settle_dt); otherwise it starts from the skinned motion's velocity at dt. HOOD: 0.5. Without
  /// moving_starts it applies only while rollouts are 1 step long (longer ones always settle).
  double settle_probability = 0.5;
  /// true: a non-settling start follows the motion from its first step (body at t-1, t, t+1,
  /// the garment's skinned velocity, the same noise on both frames so the velocity stays
  /// clean), at every rollout length. false (the first 4073 iterations of models/default): the
  /// first step holds the body static and the two frames get independent noise. Evaluation
  /// states move with the body; the static variant never showed the network a moving garment
  /// with a moving body before step 2.
  bool moving_starts = true;
  /// The probability that a non-settling moving start releases the garment at rest: its
  /// skinned pose at the start frame with zero velocity while the body moves on, as the node and
  /// hood_eval start (at frame 0). 0: every moving start takes the skinned velocity.
  double rest_start_probability = 0.0;
  /// The probability that a sequence starts from a relaxed state instead of a skinned one: the
  /// garment at a frame of a Newton rollout (converged steps of the same potential, released at
  /// rest at frame 0 as hood_eval and the node start) of relaxed_trajectories rollouts built
  /// when the trainer starts, each of a random training garment, training motion and material,
  /// relaxed_frames frames long. Skinned starts carry tens of mJ of stretch that the loss spends
  /// its gradient on; a relaxed garment shows the network the small forces of cloth near
  /// equilibrium. The loss stays the self-supervised potential: Newton only supplies where a
  /// sequence starts. 0: none (and no rollout is built).
  double relaxed_start_probability = 0.0;
  int relaxed_trajectories = 4;
  int relaxed_frames = 60;
  /// The probability that an iteration's sequences (after the warm-up) first advance by the
  /// network itself, without gradient, for 1 to network_start_max_steps steps (uniform, the
  /// same count for the whole batch), before the steps the loss is taken on: the network then
  /// learns from the states its own errors lead to, at the cost of those extra forward passes.
  /// 0: never (and no random draw is made, so such a config trains as before).
  double network_start_probability = 0.0;
  int network_start_max_steps = 8;
  /// Nearest body and pinned vertices voting for a garment vertex's skinning frames, and the
  /// smoothing of the weights over the garment (training_data.h SkinningOptions).
  int skinning_neighbors = 8;
  int skinning_smoothing = 150;

  // ---- optimisation ----
  std::int64_t iterations = 20000;
  int batch_size = 4;  ///< sequences (each its own garment, motion, material) per step
  std::uint64_t seed = 1;
  /// Iterations that only collect normaliser statistics (no optimiser step); then frozen.
  int warmup_iterations = 100;
  double learning_rate = 5e-5;
  double lr_decay_rate = 0.5;  ///< lr multiplied by this every lr_decay_iterations
  std::int64_t lr_decay_iterations = 50000;
  double grad_clip = 1.0;  ///< max global gradient norm (<= 0: off)
  /// How each sequence's step loss is scaled before the batch mean:
  /// "energy": the incremental potential as it is (HOOD), so the steps with the most energy to
  /// lose (a stretched skinned start) dominate the gradient;
  /// "newton_gap": divided by the step's gap E(coast) - E(x_1), with x_1 one Newton iteration
  /// from coasting (nearly the optimum: hood_eval's newton_1 reaches r < 0.01), so each step's
  /// loss reads as hood_eval's r - 1 plus a constant and a garment near equilibrium weighs as
  /// much as a stretched one. Costs one sparse Cholesky per sequence and step.
  std::string loss_scale = "energy";
  double loss_gap_floor = 1e-6;  ///< J, the smallest gap divided by ("newton_gap")
  /// J, the largest gap divided by ("newton_gap"; 0: none): a step with more at stake than this
  /// (a body pushing into the garment, whose cubic penalty fills the gap) then weighs in
  /// proportion to its gap, as under "energy", rather than as its r alone, which halves a
  /// penetration's depth for an r of 0.1.
  double loss_gap_ceiling = 0;
  RolloutSchedule rollout;
  CollisionRamp collision;
  int threads = 0;  ///< torch threads; 0: every core

  // ---- output ----
  std::int64_t checkpoint_every = 500;
  std::int64_t log_every = 10;    ///< progress line and CSV row every this many iterations
  std::int64_t plot_every = 500;  ///< loss-curve PNG

  EvalConfig eval;

  /// Reads and validates a YAML file. Missing keys keep their defaults; unknown keys are
  /// errors (they are usually typos). A top-level `base: FILE` (relative to the file's folder)
  /// reads that configuration first and this file's keys go over it. Throws TrainError naming
  /// the file and the key (also for a missing base or a chain of more than 8 bases).
  static TrainConfig load(const std::string& path);
  /// As load(), from YAML text; `name` is used in messages.
  static TrainConfig parse(const std::string& yaml, const std::string& name);
  /// Throws TrainError naming the file and the bad value (also for an invalid network config
  /// or physics parameters).
  void validate() const;
  /// The configuration as YAML (every key), readable by parse().
  std::string to_yaml() const;
};

}  // namespace hood_cloth
