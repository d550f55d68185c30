// Shared by the harnesses: with HOOD_FUZZ_VERBOSE=1 in the environment, the errors the loaders
// report are printed (to see what a seed or a crash input is rejected for).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <exception>

namespace hood_cloth::fuzz {

inline void rejected(const std::exception& e) {
  static const bool verbose = std::getenv("HOOD_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "rejected: %s\n", e.what());
}

inline void accepted(const char* what) {
  static const bool verbose = std::getenv("HOOD_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "accepted: %s\n", what);
}

}  // namespace hood_cloth::fuzz
