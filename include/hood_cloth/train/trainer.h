// hood_train's self-supervised training loop (method doc section 5): random sequences (garment,
// training motion, start frame, material), the settling first step, initial noise, the rollout
// curriculum with one optimiser update per step on detached inputs, the collision weight ramp,
// Adam with a step-decayed learning rate and gradient clipping, batches of several sequences
// concatenated into one graph, normaliser warm-up, checkpoints with resume, a CSV log, loss
// curves and the exported model. libtorch stays behind this header.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/train/distributed.h"
#include "hood_cloth/train/train_config.h"

namespace hood_cloth {

/// One iteration's record (energies in J, averaged over the batch and the rollout's steps).
struct LossRow {
  std::int64_t iteration = 0;  ///< 0-based
  int rollout_steps = 0;
  double learning_rate = 0, collision_weight = 0;
  /// Terms of the potential at the network's prediction (IncrementalPotential::Term order),
  /// evaluated in double by the Eigen implementation.
  std::array<double, IncrementalPotential::kNumTerms> terms{};
  double total = 0;
  /// total minus the potential of coasting (x_{t+1} = 2 x_t - x_{t-1}): < 0 means the network
  /// beats simply continuing the motion. Gravity's large constant part cancels here.
  double excess = 0;
  double grad_norm = 0;     ///< before clipping (0 during warm-up)
  int skipped_updates = 0;  ///< steps whose gradient was not finite (no update made)
  double seconds = 0;       ///< wall time of the iteration
  bool warmup = false;
  /// Steps the network advanced the batch without gradient before the loss steps
  /// (data.network_start_probability); 0 for none.
  int lead_steps = 0;
};

/// Where and how to train.
struct TrainOptions {
  /// Folder for checkpoint.safetensors, model.safetensors, log.csv, loss.png, config.yaml
  /// (created when missing).
  std::string output_dir;
  /// Total iterations to reach; -1: the config's.
  std::int64_t iterations = -1;
  /// Continue from output_dir/checkpoint.safetensors when it exists.
  bool resume = true;
  /// Progress lines go here (nullptr: none).
  std::ostream* log = nullptr;
  /// Body motions (TrainingData's `motions`; those not held out are trained on). Empty: the
  /// procedural default motions.
  std::vector<JointMotion> motions;
  /// Called by run() after every iteration with its record and the iterations per second of
  /// the last log window (e.g. the trainer node publishes it). Empty: none.
  std::function<void(const LossRow&, double iterations_per_second)> on_iteration;
  /// Polled by run() after every iteration; true ends the run early, with the checkpoint, the
  /// model and the plot written as at the end (e.g. on ROS shutdown). Empty: never.
  std::function<bool()> stop_requested;
  /// Data-parallel training (distributed.h): this process's rank in a job of world_size
  /// processes, all started with the same config. The config's batch_size is the combined batch
  /// (it must divide by world_size): each rank builds its share of the same sequences a single
  /// process would draw, the gradients are averaged over the ranks before every update, so N
  /// processes follow the single-process run up to float rounding; rank 0 alone writes the
  /// output folder and logs. Every rank resumes from its own output_dir (one shared folder, or
  /// copies of rank 0's checkpoint), and the ranks check that they resumed the same state.
  DistributedOptions distributed;
};

/// Summary of a run.
struct TrainResult {
  std::int64_t start_iteration = 0, end_iteration = 0;
  double seconds = 0;
  double iterations_per_second = 0;
  /// Optimiser steps of this run skipped for a non-finite gradient (sum of the rows').
  int skipped_updates = 0;
  std::vector<LossRow> rows;  ///< the rows of this run
};

/// The trainer. Construction builds the data, the network and the optimiser, and resumes from
/// a checkpoint when asked and present.
class Trainer {
 public:
  /// Throws TrainError on an unusable config or output folder, ModelError / SafetensorsError on
  /// a checkpoint that does not match the config.
  Trainer(const TrainConfig& config, const TrainOptions& options);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// Runs one iteration and returns its record.
  LossRow iterate();
  /// Iterates until the target iteration count, logging, checkpointing and plotting as
  /// configured; always ends with a checkpoint, the exported model and the plot.
  TrainResult run();
  /// Next iteration to run (0-based; equals the iterations done).
  std::int64_t iteration() const;
  /// Writes output_dir/checkpoint.safetensors atomically (weights, normalisers, optimiser
  /// state, RNG state, iteration, config).
  void save_checkpoint() const;
  /// Writes the model file (weights, frozen normalisers, config, schedule) to `path`.
  void export_model(const std::string& path) const;
  /// Mean excess energy (LossRow::excess, J) of one regular step (dt, skinned-motion velocity)
  /// from `sequences` start states drawn with `seed`, without updating anything: a fixed
  /// yardstick to compare networks on.
  double validation_excess(int sequences, std::uint64_t seed);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hood_cloth
