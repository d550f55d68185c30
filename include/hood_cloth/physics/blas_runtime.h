// The BLAS that CHOLMOD's supernodal kernels (and libtorch's matrix products) run on in this
// process, and CHOLMOD's OpenMP threads (SerialOpenMPScope, below). A converged Newton rollout
// depends on it: OpenBLAS on 2 threads sums in another order than on 1, and over 90 contact-rich
// frames the skirt's converged rollout ends at 15.4% largest strain against 10.0% (issue 7). The
// measuring tools therefore set its pool themselves and record what ran, rather than inherit
// OPENBLAS_NUM_THREADS from the caller's shell.
#pragma once

#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>

namespace hood_cloth {

struct BlasRuntime {
  /// "OpenBLAS" when the loaded BLAS exports OpenBLAS's entry points; "unknown" otherwise (the
  /// reference BLAS, another implementation: threads and kernels then cannot be read).
  std::string library = "unknown";
  int threads = -1;     ///< OpenBLAS's thread pool; -1 when unknown
  std::string kernels;  ///< the CPU kernels OpenBLAS picked (e.g. "Haswell"); "" when unknown
  std::string config;   ///< OpenBLAS's build line (version, options); "" when unknown
};

/// What this process's BLAS is and how it runs now. Never throws.
BlasRuntime blas_runtime();

/// Sets OpenBLAS's thread pool to `threads` (what OPENBLAS_NUM_THREADS sets at start-up).
/// Returns false, and changes nothing, when the loaded BLAS is not OpenBLAS. Throws Error when
/// threads < 1.
bool set_blas_threads(int threads);

/// A measuring tool's start: sets OpenBLAS's pool to `threads` (its --blas-threads), writes to
/// `log` a warning when the BLAS is not OpenBLAS and the line "[TOOL] " + describe(), and returns
/// blas_runtime() as it then is. Throws Error "TOOL: --blas-threads must be >= 1".
BlasRuntime use_blas_threads(int threads, const std::string& tool, std::ostream& log);

/// One line for a result file's header, e.g. "BLAS: OpenBLAS (OpenBLAS 0.3.21 NO_LAPACKE
/// DYNAMIC_ARCH NO_AFFINITY Haswell MAX_THREADS=64) on 1 thread, Haswell kernels".
std::string describe(const BlasRuntime& blas);

/// {"library", "threads", "kernels", "config"} (threads null when unknown).
nlohmann::json to_json(const BlasRuntime& blas);

/// While it lives, the OpenMP parallel regions that the constructing thread opens run on that
/// thread alone (its max-active-levels ICV is 0; other threads keep theirs); the destructor
/// restores the previous value. Why: Debian's CHOLMOD (SuiteSparse 5.12, built with OpenMP) opens
/// a region of a fixed 4 threads (`num_threads(CHOLMOD_OMP_NUM_THREADS)`, which
/// OMP_NUM_THREADS does not bound) for each supernode's few hundred entries to clear or scatter,
/// so on 2 cores its factorization spent more time handing work between threads than computing:
/// 40 steps of the cape took 8.3 s of CPU (3.0 s of it in the kernel, 0.6 M context switches)
/// and 4.0 s on one thread, with the same results to the bit. The BLAS calls inside keep
/// OpenBLAS's own pool (set_blas_threads). The runtime's entry points are looked up in the loaded
/// libraries; without an OpenMP runtime the scope does nothing. Never throws; not copyable.
class SerialOpenMPScope {
 public:
  SerialOpenMPScope();
  ~SerialOpenMPScope();
  SerialOpenMPScope(const SerialOpenMPScope&) = delete;
  SerialOpenMPScope& operator=(const SerialOpenMPScope&) = delete;

  /// Whether an OpenMP runtime is loaded, so that the scope took effect.
  bool active() const { return saved_levels_ >= 0; }

 private:
  int saved_levels_ = -1;
};

/// The calling thread's OpenMP max-active-levels (0 inside a SerialOpenMPScope); -1 when no
/// OpenMP runtime is loaded. Never throws.
int openmp_max_active_levels();

}  // namespace hood_cloth
