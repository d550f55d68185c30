#include "hood_cloth/train/torch_runtime.h"

#include <c10/core/CPUAllocator.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <new>
#include <thread>
#include <vector>

namespace hood_cloth {
namespace {

constexpr std::size_t kAlignment = 64;       // what c10's own CPU allocator guarantees
constexpr std::size_t kHeader = kAlignment;  // the block's size class, kept before the data
constexpr std::size_t kSmall = 64 << 10;     // below this the default allocator is fast enough

// Smallest quarter-octave size (2^(k/4), rounded up to 4 KiB) that holds n bytes.
std::size_t size_class(std::size_t n) {
  const double k = std::ceil(4.0 * std::log2(static_cast<double>(n)));
  std::size_t c = static_cast<std::size_t>(std::ceil(std::exp2(k / 4.0)));
  if (c < n) c = n;
  return (c + 4095) & ~static_cast<std::size_t>(4095);
}

class CachingAllocator final : public c10::Allocator {
 public:
  CachingAllocator(c10::Allocator* fallback, std::size_t max_idle)
      : fallback_(fallback), max_idle_(max_idle) {}

  c10::DataPtr allocate(std::size_t n) const override {
    if (n <= kSmall) return fallback_->allocate(n);
    const std::size_t cls = size_class(n);
    void* block = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = idle_.find(cls);
      if (it != idle_.end() && !it->second.empty()) {
        block = it->second.back();
        it->second.pop_back();
        idle_bytes_ -= cls;
      }
    }
    if (block == nullptr) {
      block = std::aligned_alloc(kAlignment, cls + kHeader);
      if (block == nullptr) throw std::bad_alloc();
      *static_cast<std::size_t*>(block) = cls;
    }
    void* data = static_cast<char*>(block) + kHeader;
    return {data, data, &release, c10::Device(c10::DeviceType::CPU)};
  }

  c10::DeleterFnPtr raw_deleter() const override { return &release; }

  static void release(void* data) {
    void* block = static_cast<char*>(data) - kHeader;
    const std::size_t cls = *static_cast<std::size_t*>(block);
    CachingAllocator& self = *instance_;
    {
      std::lock_guard<std::mutex> lock(self.mutex_);
      if (self.idle_bytes_ + cls <= self.max_idle_) {
        self.idle_[cls].push_back(block);
        self.idle_bytes_ += cls;
        return;
      }
    }
    std::free(block);
  }

  std::size_t idle_bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return idle_bytes_;
  }

  static CachingAllocator* instance_;

 private:
  c10::Allocator* fallback_;
  std::size_t max_idle_;
  mutable std::mutex mutex_;
  mutable std::map<std::size_t, std::vector<void*>> idle_;
  mutable std::size_t idle_bytes_ = 0;
};

CachingAllocator* CachingAllocator::instance_ = nullptr;
std::once_flag g_install;

}  // namespace

void install_caching_cpu_allocator(std::size_t max_idle_bytes) {
  std::call_once(g_install, [max_idle_bytes] {
    // Never destroyed: tensors may outlive every other static.
    CachingAllocator::instance_ = new CachingAllocator(c10::GetCPUAllocator(), max_idle_bytes);
    c10::SetCPUAllocator(CachingAllocator::instance_, /*priority=*/1);
  });
}

std::size_t caching_cpu_allocator_idle_bytes() {
  return CachingAllocator::instance_ != nullptr ? CachingAllocator::instance_->idle_bytes() : 0;
}

void reexec_with_passive_openmp(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // Only reached when execv failed: carry on with busy-waiting threads.
}

bool openmp_wait_policy_passive() {
  const char* v = std::getenv("OMP_WAIT_POLICY");
  return v != nullptr && ::strcasecmp(v, "passive") == 0;
}

int configure_torch_runtime(int threads) {
  const int n =
      threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
  install_caching_cpu_allocator();
  return n;
}

}  // namespace hood_cloth
