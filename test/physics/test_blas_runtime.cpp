// The BLAS runtime the measuring tools set and record: its thread pool is set and read back, the
// record names it, and a bad thread count is refused.
#include <gtest/gtest.h>

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/blas_runtime.h"

namespace hood_cloth {
namespace {

TEST(BlasRuntime, SetsAndReadsOpenBlasThreads) {
  const BlasRuntime before = blas_runtime();
  if (before.library != "OpenBLAS") {
    // The project's install script puts OpenBLAS behind libblas.so.3; another BLAS is reported,
    // not changed.
    EXPECT_FALSE(set_blas_threads(1));
    EXPECT_EQ(blas_runtime().threads, -1);
    GTEST_SKIP() << "the loaded BLAS is not OpenBLAS";
  }
  EXPECT_GE(before.threads, 1);
  EXPECT_FALSE(before.kernels.empty());
  EXPECT_NE(before.config.find("OpenBLAS"), std::string::npos) << before.config;

  ASSERT_TRUE(set_blas_threads(1));
  const BlasRuntime one = blas_runtime();
  EXPECT_EQ(one.threads, 1);
  EXPECT_NE(describe(one).find("on 1 thread,"), std::string::npos) << describe(one);
  EXPECT_EQ(to_json(one).at("threads"), 1);
  EXPECT_EQ(to_json(one).at("kernels"), one.kernels);

  ASSERT_TRUE(set_blas_threads(2));
  EXPECT_EQ(blas_runtime().threads, 2);
  EXPECT_NE(describe(blas_runtime()).find("on 2 threads"), std::string::npos);
  set_blas_threads(before.threads);
}

TEST(BlasRuntime, UnknownLibraryIsSaidSo) {
  const BlasRuntime unknown;
  EXPECT_EQ(describe(unknown), "BLAS: unknown (threads and kernels unknown)");
  EXPECT_TRUE(to_json(unknown).at("threads").is_null());
}

TEST(BlasRuntime, RefusesFewerThanOneThread) {
  EXPECT_THROW(set_blas_threads(0), Error);
  EXPECT_THROW(set_blas_threads(-3), Error);
}

}  // namespace
}  // namespace hood_cloth
