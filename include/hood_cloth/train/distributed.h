// Data-parallel training across processes on PyTorch's distributed engine (c10d): a Gloo process
// group whose ranks meet through a TCPStore hosted by rank 0. The trainer all-reduces its
// gradients, normaliser statistics and log rows through it (trainer.h).
#pragma once

#include <memory>
#include <string>

namespace at {
class Tensor;  // torch::Tensor; the header stays free of libtorch's
}  // namespace at

namespace hood_cloth {

/// Where this process sits in a training job (hood_train --rank/--world-size/--master-addr/
/// --master-port, or torchrun's RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT).
struct DistributedOptions {
  int rank = 0;        ///< in [0, world_size)
  int world_size = 1;  ///< processes in the job; 1: no communication at all
  /// Host of rank 0's TCPStore (the rendezvous), reachable from every process.
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;  ///< TCP port of the rendezvous, in [1, 65535]
  /// s: how long to wait for the other processes at the rendezvous and in every collective.
  double timeout_seconds = 600;

  /// Throws TrainError naming the bad value.
  void validate() const;
  /// The options from the environment variables RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT
  /// where they are set (as torchrun sets them), else those of `defaults`. Throws TrainError on a
  /// value that is not a number.
  static DistributedOptions from_environment(DistributedOptions defaults);
};

/// A Gloo process group of world_size processes. With world_size 1 every operation is a no-op
/// and no socket is opened.
class Communicator {
 public:
  /// Joins the group: rank 0 hosts the TCPStore at master_addr:master_port, the others connect
  /// to it; returns when all world_size processes have joined. Throws TrainError on invalid
  /// options and when the rendezvous fails or times out.
  explicit Communicator(const DistributedOptions& options);
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }
  /// Replaces the contiguous CPU tensor `t` with its sum over all ranks (every rank must call
  /// it with the same shape and dtype, in the same order). Throws TrainError when the
  /// collective fails (e.g. a peer died).
  void all_reduce_sum(at::Tensor& t);

 private:
  DistributedOptions options_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hood_cloth
