#include "hood_cloth/train/distributed.h"

#include <fmt/format.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#define USE_C10D_GLOO 1
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "hood_cloth/train/train_config.h"

namespace hood_cloth {
namespace {

int env_int(const char* name, int fallback) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') return fallback;
  char* end = nullptr;
  const long v = std::strtol(value, &end, 10);
  if (end == value || *end != '\0') {
    throw TrainError(fmt::format("environment variable {}='{}' is not an integer", name, value));
  }
  return static_cast<int>(v);
}

}  // namespace

void DistributedOptions::validate() const {
  if (world_size < 1) {
    throw TrainError(fmt::format("distributed: world size must be >= 1, got {}", world_size));
  }
  if (rank < 0 || rank >= world_size) {
    throw TrainError(fmt::format("distributed: rank {} is outside [0, {}) (world size {})", rank,
                                 world_size, world_size));
  }
  if (master_port < 1 || master_port > 65535) {
    throw TrainError(fmt::format("distributed: master port {} is not in [1, 65535]", master_port));
  }
  if (world_size > 1 && master_addr.empty()) {
    throw TrainError("distributed: no master address given");
  }
  if (!std::isfinite(timeout_seconds) || timeout_seconds <= 0) {
    throw TrainError(fmt::format("distributed: timeout must be > 0 s, got {}", timeout_seconds));
  }
}

DistributedOptions DistributedOptions::from_environment(DistributedOptions defaults) {
  DistributedOptions o = defaults;
  o.rank = env_int("RANK", o.rank);
  o.world_size = env_int("WORLD_SIZE", o.world_size);
  o.master_port = env_int("MASTER_PORT", o.master_port);
  if (const char* addr = std::getenv("MASTER_ADDR"); addr != nullptr && *addr != '\0') {
    o.master_addr = addr;
  }
  return o;
}

struct Communicator::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

Communicator::Communicator(const DistributedOptions& options) : options_(options) {
  options_.validate();
  if (options_.world_size == 1) return;
  impl_ = std::make_unique<Impl>();
  const auto timeout = std::chrono::milliseconds(static_cast<long>(1e3 * options_.timeout_seconds));
  const std::string where =
      fmt::format("distributed: rank {} of {} at {}:{}", options_.rank, options_.world_size,
                  options_.master_addr, options_.master_port);
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<std::uint16_t>(options_.master_port);
    store_options.isServer = options_.rank == 0;
    store_options.numWorkers = static_cast<std::size_t>(options_.world_size);
    store_options.waitWorkers = true;
    store_options.timeout = timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(options_.master_addr, store_options);
    auto group_options = c10d::ProcessGroupGloo::Options::create(timeout);
    // The interface that reaches the master: the right one on a multi-homed machine too.
    group_options->devices.push_back(
        c10d::ProcessGroupGloo::createDeviceForHostname(options_.master_addr));
    group_options->threads = 1;
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, options_.rank,
                                                               options_.world_size, group_options);
  } catch (const std::exception& e) {
    throw TrainError(fmt::format("{}: rendezvous failed: {}", where, e.what()));
  }
}

Communicator::~Communicator() = default;

void Communicator::all_reduce_sum(at::Tensor& t) {
  if (!impl_) return;
  try {
    std::vector<torch::Tensor> tensors{t};
    impl_->group->allreduce(tensors)->wait();
  } catch (const std::exception& e) {
    throw TrainError(
        fmt::format("distributed: rank {}: all-reduce failed: {}", options_.rank, e.what()));
  }
}

}  // namespace hood_cloth
