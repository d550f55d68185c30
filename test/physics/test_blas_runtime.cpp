// The BLAS runtime the measuring tools set and record: its thread pool is set and read back, the
// record names it, and a bad thread count is refused. The serial OpenMP scope: per thread,
// restored, and CHOLMOD factorizes inside it without starting threads.
#include <gtest/gtest.h>

#include <Eigen/CholmodSupport>
#include <algorithm>
#include <optional>
#include <thread>

#include "hood_cloth/core/types.h"
#include "hood_cloth/physics/blas_runtime.h"
#include "physics_test_util.h"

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

TEST(SerialOpenMPScope, ZeroesThisThreadsLevelsOnlyAndRestoresThem) {
  const int before = openmp_max_active_levels();
  if (before < 0) GTEST_SKIP() << "no OpenMP runtime is loaded (CHOLMOD built without OpenMP)";
  {
    const SerialOpenMPScope outer;
    EXPECT_TRUE(outer.active());
    EXPECT_EQ(openmp_max_active_levels(), 0);
    int other_thread = -2;
    std::thread([&] { other_thread = openmp_max_active_levels(); }).join();
    EXPECT_EQ(other_thread, before);
    {
      const SerialOpenMPScope inner;
      EXPECT_EQ(openmp_max_active_levels(), 0);
    }
    EXPECT_EQ(openmp_max_active_levels(), 0);  // the inner scope restores the outer's value
  }
  EXPECT_EQ(openmp_max_active_levels(), before);
}

// CHOLMOD's supernodal factorization of a cloth-like matrix (a 20 x 20 grid's Laplacian, 3 DOFs
// per vertex, shifted to be positive definite) on a fresh thread: how many threads it left
// running beside that thread, with or without the scope. libgomp keeps a thread's team alive
// until the thread exits, so the count is read before the thread ends.
int threads_started_by_a_factorization(bool serial) {
  const TriMesh mesh = test::grid_mesh(20, 20, 0.2, 0.2);
  const int dofs = 3 * static_cast<int>(mesh.vertices.rows());
  std::vector<Eigen::Triplet<double>> entries;
  for (int d = 0; d < dofs; ++d) entries.emplace_back(d, d, 7.0);
  for (int f = 0; f < mesh.faces.rows(); ++f) {
    for (int e = 0; e < 3; ++e) {
      const int a = mesh.faces(f, e), b = mesh.faces(f, (e + 1) % 3);
      for (int c = 0; c < 3; ++c)
        entries.emplace_back(3 * std::max(a, b) + c, 3 * std::min(a, b) + c, -0.5);
    }
  }
  Eigen::SparseMatrix<double> lower(dofs, dofs);
  lower.setFromTriplets(entries.begin(), entries.end());
  int started = -1;
  std::thread([&] {
    const int before = test::process_threads();
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
    std::optional<SerialOpenMPScope> scope;
    if (serial) scope.emplace();
    llt.compute(lower);
    EXPECT_EQ(llt.info(), Eigen::Success);
    started = test::process_threads() - before;
  }).join();
  return started;
}

TEST(SerialOpenMPScope, CholmodFactorizesInsideItOnTheCallingThreadAlone) {
  if (openmp_max_active_levels() < 0) GTEST_SKIP() << "no OpenMP runtime is loaded";
  ASSERT_TRUE(set_blas_threads(1) || blas_runtime().library != "OpenBLAS");
  const int without = threads_started_by_a_factorization(false);
  if (without == 0) GTEST_SKIP() << "this CHOLMOD opens no OpenMP team: nothing to keep serial";
  EXPECT_GT(without, 0);  // Debian's SuiteSparse 5.12: a team of 4 (3 threads beside the caller)
  EXPECT_EQ(threads_started_by_a_factorization(true), 0);
}

}  // namespace
}  // namespace hood_cloth
