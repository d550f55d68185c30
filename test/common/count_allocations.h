// Counts the heap allocations of a test binary, so that a test can check that a call allocates
// nothing: replaces the global operator new/delete. Include it from exactly one source file of
// a test binary (the replacements must be defined once per program).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace hood_cloth::testing {
/// Calls of operator new (any form) so far in this process.
inline std::atomic<std::int64_t> allocations{0};
}  // namespace hood_cloth::testing

// GCC 12 takes a replaced operator delete calling free() for a mismatch (a false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  hood_cloth::testing::allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
