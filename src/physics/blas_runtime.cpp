#include "hood_cloth/physics/blas_runtime.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <ostream>

#include "hood_cloth/core/types.h"

namespace hood_cloth {
namespace {

// Entry points looked up in the loaded libraries. OpenBLAS's: libcholmod links the generic
// libblas.so.3, which Debian's alternatives point at OpenBLAS or at the reference BLAS, so a link
// against libopenblas would be wrong on a machine that picked the other.
template <typename Fn>
Fn loaded_symbol(const char* name) {
  return reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, name));
}

// libgomp's (or another runtime's) per-thread ICV accessors, looked up once: the project links
// no OpenMP runtime itself; CHOLMOD brings one.
struct OpenMPLevels {
  int (*get)() = nullptr;
  void (*set)(int) = nullptr;
};

const OpenMPLevels& openmp_levels() {
  static const OpenMPLevels levels = [] {
    OpenMPLevels l;
    l.get = loaded_symbol<int (*)()>("omp_get_max_active_levels");
    l.set = loaded_symbol<void (*)(int)>("omp_set_max_active_levels");
    if (l.get == nullptr || l.set == nullptr) l = OpenMPLevels{};
    return l;
  }();
  return levels;
}

}  // namespace

SerialOpenMPScope::SerialOpenMPScope() {
  const OpenMPLevels& omp = openmp_levels();
  if (omp.get == nullptr) return;
  saved_levels_ = omp.get();
  omp.set(0);
}

SerialOpenMPScope::~SerialOpenMPScope() {
  if (saved_levels_ >= 0) openmp_levels().set(saved_levels_);
}

int openmp_max_active_levels() {
  const OpenMPLevels& omp = openmp_levels();
  return omp.get == nullptr ? -1 : omp.get();
}

BlasRuntime blas_runtime() {
  BlasRuntime blas;
  const auto get_threads = loaded_symbol<int (*)()>("openblas_get_num_threads");
  if (get_threads == nullptr) return blas;
  blas.library = "OpenBLAS";
  blas.threads = get_threads();
  if (const auto corename = loaded_symbol<char* (*)()>("openblas_get_corename")) {
    if (const char* name = corename()) blas.kernels = name;
  }
  if (const auto config = loaded_symbol<char* (*)()>("openblas_get_config")) {
    if (const char* text = config()) blas.config = text;
  }
  return blas;
}

bool set_blas_threads(int threads) {
  if (threads < 1) throw Error(fmt::format("BLAS threads must be >= 1 (got {})", threads));
  const auto set = loaded_symbol<void (*)(int)>("openblas_set_num_threads");
  if (set == nullptr) return false;
  set(threads);
  return true;
}

BlasRuntime use_blas_threads(int threads, const std::string& tool, std::ostream& log) {
  if (threads < 1) throw Error(tool + ": --blas-threads must be >= 1");
  if (!set_blas_threads(threads)) {
    log << tool << ": the BLAS is not OpenBLAS; --blas-threads has no effect\n";
  }
  BlasRuntime blas = blas_runtime();
  log << "[" << tool << "] " << describe(blas) << "\n";
  return blas;
}

std::string describe(const BlasRuntime& blas) {
  if (blas.threads < 0) return "BLAS: " + blas.library + " (threads and kernels unknown)";
  return fmt::format("BLAS: {}{} on {} thread{}{}", blas.library,
                     blas.config.empty() ? "" : " (" + blas.config + ")", blas.threads,
                     blas.threads == 1 ? "" : "s",
                     blas.kernels.empty() ? "" : ", " + blas.kernels + " kernels");
}

nlohmann::json to_json(const BlasRuntime& blas) {
  return {{"library", blas.library},
          {"threads", blas.threads < 0 ? nlohmann::json() : nlohmann::json(blas.threads)},
          {"kernels", blas.kernels},
          {"config", blas.config}};
}

}  // namespace hood_cloth
