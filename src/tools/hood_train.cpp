// hood_train: self-supervised HOOD training on the default scene (method doc section 5).
//   hood_train --config config/train/default.yaml --output-dir out/train [--iterations N]
// Resumes from <output-dir>/checkpoint.safetensors when present (unless --fresh). Ctrl-C stops
// after the current iteration with a checkpoint. Data-parallel over N processes (trainer.h):
//   hood_train ... --world-size N --rank R --master-addr HOST --master-port PORT
// (or torchrun's RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT environment variables).
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>

#include "hood_cloth/ros/training_motions.h"
#include "hood_cloth/train/torch_runtime.h"
#include "hood_cloth/train/trainer.h"

namespace {
std::atomic<bool> interrupted{false};
}  // namespace

int main(int argc, char** argv) {
  hood_cloth::reexec_with_passive_openmp(argv);
  CLI::App app{"Self-supervised HOOD training (incremental-potential loss, no simulated data)"};
  std::string config_path, output_dir;
  std::int64_t iterations = -1;
  bool fresh = false;
  app.add_option("--config", config_path, "training configuration (YAML)")->required();
  app.add_option("--output-dir", output_dir, "folder for checkpoint, model, log.csv, loss.png")
      ->required();
  app.add_option("--iterations", iterations, "total iterations to reach (default: the config's)");
  app.add_flag("--fresh", fresh, "ignore an existing checkpoint and start over");
  hood_cloth::DistributedOptions distributed;
  try {
    distributed = hood_cloth::DistributedOptions::from_environment(distributed);
  } catch (const std::exception& e) {
    std::cerr << "hood_train: " << e.what() << std::endl;
    return 1;
  }
  app.add_option("--world-size", distributed.world_size,
                 "processes of a data-parallel job (default: $WORLD_SIZE or 1)");
  app.add_option("--rank", distributed.rank, "this process's rank in [0, world size)");
  app.add_option("--master-addr", distributed.master_addr,
                 "host of rank 0, where the processes meet (default: $MASTER_ADDR or 127.0.0.1)");
  app.add_option("--master-port", distributed.master_port,
                 "TCP port of the rendezvous on the master (default: $MASTER_PORT or 29500)");
  app.add_option("--dist-timeout", distributed.timeout_seconds,
                 "s to wait for the other processes (rendezvous and each step)");
  CLI11_PARSE(app, argc, argv);
  try {
    const hood_cloth::TrainConfig config = hood_cloth::TrainConfig::load(config_path);
    hood_cloth::TrainOptions options;
    options.output_dir = output_dir;
    options.iterations = iterations;
    options.resume = !fresh;
    options.log = &std::cout;
    options.distributed = distributed;
    // Ctrl-C / SIGTERM: finish the iteration, write the checkpoint and the model, exit.
    std::signal(SIGINT, [](int) { interrupted = true; });
    std::signal(SIGTERM, [](int) { interrupted = true; });
    options.stop_requested = [] { return interrupted.load(); };
    options.motions = hood_cloth::read_training_motions(config.train_motions,
                                                        config.held_out_motions, config_path);
    hood_cloth::Trainer(config, options).run();
  } catch (const std::exception& e) {
    std::cerr << "hood_train: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
