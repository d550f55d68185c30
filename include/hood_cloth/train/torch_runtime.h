// Process-wide libtorch settings that decide whether CPU training is fast: the thread count, a
// caching allocator for large tensors, and OpenMP's wait policy.
//
// Measured here (2 shared cores, latent 64, 4 garments per batch): one training step took ~15 s
// with the defaults and ~2.2 s with OMP_WAIT_POLICY=PASSIVE; a ReLU over a 12 MB tensor took
// 27 ms with freshly faulted pages and 0.5 ms with reused ones.
#pragma once

#include <cstddef>

namespace hood_cloth {

/// Makes libtorch allocate CPU tensors of more than 64 KiB from a process-wide cache: block
/// sizes are rounded up to quarter-octave classes (at most 19% waste), freed blocks go back to
/// their class, and idle blocks beyond `max_idle_bytes` in total are returned to the system.
/// Training allocates and frees such tensors every step, and with the default allocator each
/// comes back from the kernel as fresh pages whose faults cost more than the arithmetic.
/// Smaller tensors keep the default allocator. Idempotent; thread-safe. Tensors allocated
/// before the call keep their own deleter.
void install_caching_cpu_allocator(std::size_t max_idle_bytes = std::size_t{2} << 30);

/// Bytes currently held idle by the cache (0 before installation).
std::size_t caching_cpu_allocator_idle_bytes();

/// libtorch's OpenMP threads busy-wait between parallel regions by default; next to OpenBLAS's
/// own threads on a machine with few cores they take the cores from the work (the ~7x above).
/// libgomp reads OMP_WAIT_POLICY only when it loads, so when the variable is unset this sets it
/// to PASSIVE and re-executes the program (/proc/self/exe with `argv`); it returns only when the
/// variable was already set (the user's choice is kept) or the re-execution failed. Call it
/// first thing in main().
void reexec_with_passive_openmp(char** argv);

/// Whether OMP_WAIT_POLICY is set to PASSIVE in this process.
bool openmp_wait_policy_passive();

/// Sets libtorch's intra-op threads (`threads` <= 0: every core) and installs the caching
/// allocator. Returns the thread count in effect.
int configure_torch_runtime(int threads);

}  // namespace hood_cloth
