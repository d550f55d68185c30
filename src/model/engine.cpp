#include "hood_cloth/model/engine.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define HOOD_ENGINE_X86 1
#endif

namespace hood_cloth {
namespace {

constexpr float kLayerNormEps = 1e-5f;  // torch::nn::LayerNorm's default, as the model format says
constexpr int kPanel = 16;              // output columns per SIMD micro-kernel panel (2 x 8 floats)
constexpr int kTileRows = 6;            // rows per SIMD micro-kernel tile (12 accumulators)
constexpr int kTileRows512 = 8;         // rows per AVX-512 tile: 8 x 2 panels = 16 zmm accumulators

// ---------------------------------------------------------------------------------------------
// A small persistent thread pool: run(tasks, f) calls f(task, worker) for every task, the calling
// thread taking part as worker 0. Workers spin briefly between regions (a step runs ~100 of
// them), then sleep on a condition variable.

class ThreadPool {
 public:
  explicit ThreadPool(int threads) {
    for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      generation_.fetch_add(1);
    }
    wake_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  template <class F>
  void run(int tasks, F&& f) {
    if (tasks <= 0) return;
    if (workers_.empty() || tasks == 1) {
      for (int t = 0; t < tasks; ++t) f(t, 0);
      return;
    }
    using Fn = std::remove_reference_t<F>;
    dispatch(
        tasks, [](void* ctx, int task, int worker) { (*static_cast<Fn*>(ctx))(task, worker); },
        static_cast<void*>(&f));
  }

 private:
  using TaskFn = void (*)(void*, int, int);
  static constexpr int kSpins = 20000;

  void dispatch(int tasks, TaskFn fn, void* ctx) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = fn;
      ctx_ = ctx;
      num_tasks_ = tasks;
      next_task_.store(0);
      busy_.store(static_cast<int>(workers_.size()));
      generation_.fetch_add(1);
    }
    wake_.notify_all();
    work(0);
    for (int spin = 0; spin < kSpins && busy_.load() != 0; ++spin) {
    }
    if (busy_.load() != 0) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return busy_.load() == 0; });
    }
  }
  void work(int worker) {
    for (int t = next_task_.fetch_add(1); t < num_tasks_; t = next_task_.fetch_add(1)) {
      fn_(ctx_, t, worker);
    }
  }
  void worker_loop(int worker) {
    std::uint64_t seen = 0;
    for (;;) {
      for (int spin = 0; spin < kSpins && generation_.load() == seen; ++spin) {
      }
      if (generation_.load() == seen) {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_.load() != seen; });
      }
      bool stop = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        seen = generation_.load();
        stop = stop_;
      }
      if (stop) return;
      work(worker);
      if (busy_.fetch_sub(1) == 1) {
        std::lock_guard<std::mutex> lock(mutex_);
        done_.notify_one();
      }
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<int> next_task_{0}, busy_{0};
  int num_tasks_ = 0;
  TaskFn fn_ = nullptr;
  void* ctx_ = nullptr;
  bool stop_ = false;
};

// ---------------------------------------------------------------------------------------------
// Dense layers: y = x W^T (+ b) for row-major blocks of x.

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// bfloat16 bits of `f`, rounded to nearest even as VCVTNEPS2BF16 rounds (NaN stays NaN).
std::uint16_t to_bfloat16(float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((u >> 16) | 0x40u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(u >> 16);
}

/// One linear map, stored twice: W^T (in x out, row-major) for the Eigen kernel and, when out is a
/// multiple of kPanel, in panels of kPanel output columns (panel p: in x kPanel) so the SIMD
/// micro-kernel reads it contiguously; a third time as bfloat16 panels for the BF16 kernel:
/// panel p, input pair q holds (W^T[2q][j], W^T[2q + 1][j]) for its 16 columns j, the pairs a
/// VDPBF16PS lane multiplies (an odd last input is paired with zero).
struct Dense {
  int in = 0, out = 0;
  RowMatrix wt;
  std::vector<float> panels;
  std::vector<std::uint16_t> panels_bf16;  // (out / kPanel) x pairs() x kPanel x 2
  std::vector<float> bias;                 // empty: none

  /// Input pairs of the BF16 layout.
  int pairs() const { return (in + 1) / 2; }

  template <class W>
  static Dense build(int in, int out, W&& weight, const float* bias) {
    Dense d;
    d.in = in;
    d.out = out;
    d.wt.resize(in, out);
    for (int j = 0; j < out; ++j) {
      for (int k = 0; k < in; ++k) d.wt(k, j) = weight(j, k);
    }
    if (out % kPanel == 0) {
      d.panels.resize(static_cast<size_t>(in) * out);
      for (int p = 0; p < out / kPanel; ++p) {
        for (int k = 0; k < in; ++k) {
          for (int j = 0; j < kPanel; ++j) {
            d.panels[(static_cast<size_t>(p) * in + k) * kPanel + j] = d.wt(k, p * kPanel + j);
          }
        }
      }
      const int pairs = d.pairs();
      d.panels_bf16.assign(static_cast<size_t>(pairs) * out * 2, 0);
      for (int p = 0; p < out / kPanel; ++p) {
        for (int k = 0; k < in; ++k) {
          for (int j = 0; j < kPanel; ++j) {
            d.panels_bf16[((static_cast<size_t>(p) * pairs + k / 2) * kPanel + j) * 2 + k % 2] =
                to_bfloat16(d.wt(k, p * kPanel + j));
          }
        }
      }
    }
    if (bias != nullptr) d.bias.assign(bias, bias + out);
    return d;
  }
};

enum class Init { kBias, kZero, kAccumulate };

bool cpu_has_avx2_fma() {
#if defined(HOOD_ENGINE_X86)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

bool cpu_has_avx512f() {
#if defined(HOOD_ENGINE_X86)
  return __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

bool cpu_has_avx512_bf16() {
#if defined(HOOD_ENGINE_X86)
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bf16");
#else
  return false;
#endif
}

#if defined(HOOD_ENGINE_X86)
// C[MR x 16] (=|+=) A[MR x k] * B panel [k x 16] (+ bias), optional ReLU. The accumulators stay in
// registers; each k step loads two B vectors and broadcasts MR values of A.
template <int MR>
__attribute__((target("avx2,fma"))) void micro_kernel(int k, const float* a, int lda,
                                                      const float* b, const float* bias, float* c,
                                                      int ldc, Init init, bool relu) {
  __m256 acc[MR][2];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    if (init == Init::kAccumulate) {
      acc[r][0] = _mm256_loadu_ps(c + r * ldc);
      acc[r][1] = _mm256_loadu_ps(c + r * ldc + 8);
    } else if (init == Init::kBias) {
      acc[r][0] = _mm256_loadu_ps(bias);
      acc[r][1] = _mm256_loadu_ps(bias + 8);
    } else {
      acc[r][0] = _mm256_setzero_ps();
      acc[r][1] = _mm256_setzero_ps();
    }
  }
  for (int kk = 0; kk < k; ++kk) {
    const __m256 b0 = _mm256_loadu_ps(b + kk * kPanel);
    const __m256 b1 = _mm256_loadu_ps(b + kk * kPanel + 8);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m256 av = _mm256_broadcast_ss(a + r * lda + kk);
      acc[r][0] = _mm256_fmadd_ps(av, b0, acc[r][0]);
      acc[r][1] = _mm256_fmadd_ps(av, b1, acc[r][1]);
    }
  }
  const __m256 zero = _mm256_setzero_ps();
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    if (relu) {
      acc[r][0] = _mm256_max_ps(acc[r][0], zero);
      acc[r][1] = _mm256_max_ps(acc[r][1], zero);
    }
    _mm256_storeu_ps(c + r * ldc, acc[r][0]);
    _mm256_storeu_ps(c + r * ldc + 8, acc[r][1]);
  }
}

// The kernels of 1 .. N rows (index rows - 1), for the rows left after the full tiles.
template <std::size_t... R>
constexpr auto tail_kernels(std::index_sequence<R...>) {
  return std::array{&micro_kernel<static_cast<int>(R) + 1>...};
}

__attribute__((target("avx2,fma"))) void gemm_simd(const Dense& d, int m, const float* a, int lda,
                                                   float* c, int ldc, Init init, bool relu) {
  const float* bias = d.bias.empty() ? nullptr : d.bias.data();
  if (init == Init::kBias && bias == nullptr) init = Init::kZero;
  for (int p = 0; p < d.out / kPanel; ++p) {
    const float* b = d.panels.data() + static_cast<size_t>(p) * d.in * kPanel;
    const float* bp = bias != nullptr ? bias + p * kPanel : nullptr;
    float* cp = c + p * kPanel;
    int i = 0;
    for (; i + kTileRows <= m; i += kTileRows) {
      micro_kernel<kTileRows>(d.in, a + i * lda, lda, b, bp, cp + i * ldc, ldc, init, relu);
    }
    const float* ai = a + i * lda;
    float* ci = cp + i * ldc;
    if (i < m) {
      static constexpr auto tails = tail_kernels(std::make_index_sequence<kTileRows - 1>());
      tails[static_cast<size_t>(m - i - 1)](d.in, ai, lda, b, bp, ci, ldc, init, relu);
    }
  }
}

// The accumulators of an AVX-512 tile: C, the bias or zero in; C out, with ReLU when asked.
template <int MR, int NP>
__attribute__((target("avx512f"), always_inline)) inline void load_tile_512(__m512 (&acc)[MR][NP],
                                                                            const float* bias,
                                                                            const float* c, int ldc,
                                                                            Init init) {
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
#pragma GCC unroll 2
    for (int p = 0; p < NP; ++p) {
      acc[r][p] = init == Init::kAccumulate ? _mm512_loadu_ps(c + r * ldc + p * kPanel)
                  : init == Init::kBias     ? _mm512_loadu_ps(bias + p * kPanel)
                                            : _mm512_setzero_ps();
    }
  }
}

template <int MR, int NP>
__attribute__((target("avx512f"), always_inline)) inline void store_tile_512(__m512 (&acc)[MR][NP],
                                                                             float* c, int ldc,
                                                                             bool relu) {
  // ReLU as a zero-masked max: GCC 12's _mm512_max_ps passes an undefined vector that
  // -Wmaybe-uninitialized reports.
  const __m512 zero = _mm512_setzero_ps();
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
#pragma GCC unroll 2
    for (int p = 0; p < NP; ++p) {
      _mm512_storeu_ps(c + r * ldc + p * kPanel,
                       relu ? _mm512_maskz_max_ps(0xFFFF, acc[r][p], zero) : acc[r][p]);
    }
  }
}

// The AVX-512 kernel: C[MR x 16 NP] (=|+=) A[MR x k] * NP adjacent panels, one zmm per row and
// panel. On cores with full-width 512-bit FMA units (this VM's EPYC) it does twice the AVX2
// kernel's work per instruction; the panel layout is the same.
template <int MR, int NP>
__attribute__((target("avx512f"))) void micro_kernel_512(int k, const float* a, int lda,
                                                         const float* b, std::size_t panel_stride,
                                                         const float* bias, float* c, int ldc,
                                                         Init init, bool relu) {
  __m512 acc[MR][NP];
  load_tile_512(acc, bias, c, ldc, init);
  for (int kk = 0; kk < k; ++kk) {
    __m512 bv[NP];
#pragma GCC unroll 2
    for (int p = 0; p < NP; ++p) bv[p] = _mm512_loadu_ps(b + p * panel_stride + kk * kPanel);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m512 av = _mm512_set1_ps(a[r * lda + kk]);
#pragma GCC unroll 2
      for (int p = 0; p < NP; ++p) acc[r][p] = _mm512_fmadd_ps(av, bv[p], acc[r][p]);
    }
  }
  store_tile_512(acc, c, ldc, relu);
}

template <int NP, std::size_t... R>
constexpr auto tail_kernels_512(std::index_sequence<R...>) {
  return std::array{&micro_kernel_512<static_cast<int>(R) + 1, NP>...};
}

// Rows of one group of NP panels: full tiles of kTileRows512 rows, then the remainder.
template <int NP>
__attribute__((target("avx512f"))) void gemm_panels_512(int k, int m, const float* a, int lda,
                                                        const float* b, std::size_t panel_stride,
                                                        const float* bias, float* c, int ldc,
                                                        Init init, bool relu) {
  int i = 0;
  for (; i + kTileRows512 <= m; i += kTileRows512) {
    micro_kernel_512<kTileRows512, NP>(k, a + i * lda, lda, b, panel_stride, bias, c + i * ldc, ldc,
                                       init, relu);
  }
  const float* ai = a + i * lda;
  float* ci = c + i * ldc;
  if (i < m) {
    static constexpr auto tails =
        tail_kernels_512<NP>(std::make_index_sequence<kTileRows512 - 1>());
    tails[static_cast<size_t>(m - i - 1)](k, ai, lda, b, panel_stride, bias, ci, ldc, init, relu);
  }
}

__attribute__((target("avx512f"))) void gemm_avx512(const Dense& d, int m, const float* a, int lda,
                                                    float* c, int ldc, Init init, bool relu) {
  const float* bias = d.bias.empty() ? nullptr : d.bias.data();
  if (init == Init::kBias && bias == nullptr) init = Init::kZero;
  const int panels = d.out / kPanel;
  const std::size_t stride = static_cast<std::size_t>(d.in) * kPanel;
  int p = 0;
  for (; p + 2 <= panels; p += 2) {
    gemm_panels_512<2>(d.in, m, a, lda, d.panels.data() + p * stride, stride,
                       bias != nullptr ? bias + p * kPanel : nullptr, c + p * kPanel, ldc, init,
                       relu);
  }
  if (p < panels) {
    gemm_panels_512<1>(d.in, m, a, lda, d.panels.data() + p * stride, stride,
                       bias != nullptr ? bias + p * kPanel : nullptr, c + p * kPanel, ldc, init,
                       relu);
  }
}

// ---- BF16: inputs and weights rounded to bfloat16, products summed in float32 ----------------
// VDPBF16PS adds a pair of bfloat16 products to each float lane: twice the FLOPs of an FMA per
// instruction. Rounding the operands to 8 significant bits moves the accelerations by ~1.5e-2
// of their largest value (InferenceEngine.Bf16KernelsStayWithinTheirBound, bench_engine), so it
// is a switch, off by default.

constexpr int kMaxBf16Inputs = 1024;  // widest layer input the kernel's stack tile takes

#define HOOD_BF16_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16")))

// C[MR x 16 NP] (=|+=) A[MR x 2 pairs] * NP adjacent BF16 panels; `a` holds each row's bfloat16
// pairs as 32-bit words (lda words apart).
template <int MR, int NP>
HOOD_BF16_TARGET void micro_kernel_bf16(int pairs, const std::uint32_t* a, int lda,
                                        const std::uint16_t* b, std::size_t panel_stride,
                                        const float* bias, float* c, int ldc, Init init,
                                        bool relu) {
  __m512 acc[MR][NP];
  load_tile_512(acc, bias, c, ldc, init);
  for (int q = 0; q < pairs; ++q) {
    __m512bh bv[NP];
#pragma GCC unroll 2
    for (int p = 0; p < NP; ++p) {
      bv[p] = reinterpret_cast<__m512bh>(
          _mm512_loadu_si512(b + p * panel_stride + static_cast<std::size_t>(q) * 2 * kPanel));
    }
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m512bh av = reinterpret_cast<__m512bh>(
          _mm512_set1_epi32(static_cast<int>(a[static_cast<std::size_t>(r) * lda + q])));
#pragma GCC unroll 2
      for (int p = 0; p < NP; ++p) acc[r][p] = _mm512_dpbf16_ps(acc[r][p], av, bv[p]);
    }
  }
  store_tile_512(acc, c, ldc, relu);
}

template <int NP, std::size_t... R>
constexpr auto tail_kernels_bf16(std::index_sequence<R...>) {
  return std::array{&micro_kernel_bf16<static_cast<int>(R) + 1, NP>...};
}

// Rows [0, m) of A (row r at a + r lda, `in` floats) as bfloat16, `2 pairs` per row (an odd
// last input paired with zero), into out.
HOOD_BF16_TARGET void rows_to_bf16(const float* a, int lda, int m, int in, std::uint16_t* out) {
  const int width = 2 * ((in + 1) / 2);
  for (int r = 0; r < m; ++r) {
    const float* src = a + static_cast<std::size_t>(r) * lda;
    std::uint16_t* dst = out + static_cast<std::size_t>(r) * width;
    int k = 0;
    for (; k + 16 <= in; k += 16) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst + k),
                          reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(_mm512_loadu_ps(src + k))));
    }
    if (k < in) {
      const __mmask16 mask = static_cast<__mmask16>((1u << (in - k)) - 1u);
      _mm256_mask_storeu_epi16(
          dst + k, mask,
          reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(mask, src + k))));
    }
    if (in % 2 != 0) dst[in] = 0;
  }
}

// One tile of up to kTileRows512 rows is converted once, then run against every panel (the
// layer's bfloat16 weights, in x out x 2 bytes, stay in L1/L2 across tiles).
HOOD_BF16_TARGET void gemm_bf16(const Dense& d, int m, const float* a, int lda, float* c, int ldc,
                                Init init, bool relu) {
  const float* bias = d.bias.empty() ? nullptr : d.bias.data();
  if (init == Init::kBias && bias == nullptr) init = Init::kZero;
  const int panels = d.out / kPanel;
  const int pairs = d.pairs();
  const std::size_t stride = static_cast<std::size_t>(pairs) * 2 * kPanel;
  alignas(64) std::uint32_t tile[kTileRows512 * (kMaxBf16Inputs / 2)];
  static constexpr auto tails1 = tail_kernels_bf16<1>(std::make_index_sequence<kTileRows512>());
  static constexpr auto tails2 = tail_kernels_bf16<2>(std::make_index_sequence<kTileRows512>());
  for (int i = 0; i < m; i += kTileRows512) {
    const int rows = std::min(kTileRows512, m - i);
    rows_to_bf16(a + static_cast<std::size_t>(i) * lda, lda, rows, d.in,
                 reinterpret_cast<std::uint16_t*>(tile));
    float* ci = c + static_cast<std::size_t>(i) * ldc;
    int p = 0;
    for (; p + 2 <= panels; p += 2) {
      tails2[static_cast<size_t>(rows - 1)](pairs, tile, pairs, d.panels_bf16.data() + p * stride,
                                            stride, bias != nullptr ? bias + p * kPanel : nullptr,
                                            ci + p * kPanel, ldc, init, relu);
    }
    if (p < panels) {
      tails1[static_cast<size_t>(rows - 1)](pairs, tile, pairs, d.panels_bf16.data() + p * stride,
                                            stride, bias != nullptr ? bias + p * kPanel : nullptr,
                                            ci + p * kPanel, ldc, init, relu);
    }
  }
}
#undef HOOD_BF16_TARGET
#endif

void gemm_eigen(const Dense& d, int m, const float* a, int lda, float* c, int ldc, Init init,
                bool relu) {
  using Stride = Eigen::OuterStride<>;
  const Eigen::Map<const RowMatrix, 0, Stride> am(a, m, d.in, Stride(lda));
  Eigen::Map<RowMatrix, 0, Stride> cm(c, m, d.out, Stride(ldc));
  if (init == Init::kAccumulate) {
    cm.noalias() += am * d.wt;
  } else {
    cm.noalias() = am * d.wt;
    if (init == Init::kBias && !d.bias.empty()) {
      cm.rowwise() += Eigen::Map<const Eigen::RowVectorXf>(d.bias.data(), d.out);
    }
  }
  if (relu) cm = cm.cwiseMax(0.0f);
}

/// Which matrix kernels the engine runs.
enum class Kernels { kPortable, kAvx2, kAvx512, kAvx512Bf16 };

/// C[m x out] (=|+=) A[m x in] W^T (+ b), then ReLU when asked; rows lda / ldc floats apart.
void gemm(const Dense& d, int m, const float* a, int lda, float* c, int ldc, Init init, bool relu,
          Kernels kernels) {
  if (m <= 0) return;
#if defined(HOOD_ENGINE_X86)
  if (kernels == Kernels::kAvx512Bf16 && !d.panels_bf16.empty() && d.in <= kMaxBf16Inputs) {
    gemm_bf16(d, m, a, lda, c, ldc, init, relu);
    return;
  }
  if ((kernels == Kernels::kAvx512 || kernels == Kernels::kAvx512Bf16) && !d.panels.empty()) {
    gemm_avx512(d, m, a, lda, c, ldc, init, relu);
    return;
  }
  if (kernels != Kernels::kPortable && !d.panels.empty()) {
    gemm_simd(d, m, a, lda, c, ldc, init, relu);
    return;
  }
#endif
  (void)kernels;
  gemm_eigen(d, m, a, lda, c, ldc, init, relu);
}

void relu_rows(float* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) x[i] = std::max(x[i], 0.0f);
}

#if defined(HOOD_ENGINE_X86)
__attribute__((target("avx2,fma"))) float horizontal_sum(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}

// LayerNorm of rows whose width is a multiple of 8 (the scalar loops do not vectorise: their
// sums would need reassociation).
__attribute__((target("avx2,fma"))) void layer_norm_rows_simd(float* x, int m, int width,
                                                              const float* gamma,
                                                              const float* beta) {
  const float inv_width = 1.0f / static_cast<float>(width);
  for (int i = 0; i < m; ++i) {
    float* row = x + static_cast<size_t>(i) * width;
    __m256 acc = _mm256_setzero_ps();
    for (int j = 0; j < width; j += 8) acc = _mm256_add_ps(acc, _mm256_loadu_ps(row + j));
    const __m256 mean = _mm256_set1_ps(horizontal_sum(acc) * inv_width);
    acc = _mm256_setzero_ps();
    for (int j = 0; j < width; j += 8) {
      const __m256 d = _mm256_sub_ps(_mm256_loadu_ps(row + j), mean);
      acc = _mm256_fmadd_ps(d, d, acc);
    }
    const __m256 inv =
        _mm256_set1_ps(1.0f / std::sqrt(horizontal_sum(acc) * inv_width + kLayerNormEps));
    for (int j = 0; j < width; j += 8) {
      const __m256 d = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(row + j), mean), inv);
      _mm256_storeu_ps(row + j,
                       _mm256_fmadd_ps(d, _mm256_loadu_ps(gamma + j), _mm256_loadu_ps(beta + j)));
    }
  }
}
#endif

void layer_norm_rows(float* x, int m, int width, const std::vector<float>& gamma,
                     const std::vector<float>& beta, bool simd) {
#if defined(HOOD_ENGINE_X86)
  if (simd && width % 8 == 0) {
    layer_norm_rows_simd(x, m, width, gamma.data(), beta.data());
    return;
  }
#endif
  (void)simd;
  for (int i = 0; i < m; ++i) {
    float* row = x + static_cast<size_t>(i) * width;
    float mean = 0;
    for (int j = 0; j < width; ++j) mean += row[j];
    mean /= static_cast<float>(width);
    float var = 0;
    for (int j = 0; j < width; ++j) var += (row[j] - mean) * (row[j] - mean);
    var /= static_cast<float>(width);
    const float inv = 1.0f / std::sqrt(var + kLayerNormEps);
    for (int j = 0; j < width; ++j) row[j] = (row[j] - mean) * inv * gamma[j] + beta[j];
  }
}

// ---------------------------------------------------------------------------------------------
// The repacked network.

/// An MLP after its first layer: the remaining linear layers (ReLU before each) and the optional
/// LayerNorm. Its first layer is kept by the owner, split as the owner needs.
struct MlpTail {
  std::vector<Dense> layers;
  std::vector<float> norm_weight, norm_bias;  // empty: no LayerNorm
  int out() const { return layers.back().out; }
};

/// An MLP whose first layer reads one input (encoders, decoder).
struct PlainMlp {
  Dense first;
  MlpTail tail;
};

/// An edge MLP over [v_dst, v_src, e]: [W_dst; W_src] projects nodes (2H outputs, no bias), W_e
/// (with the first bias) the edge latents.
struct EdgeMlp {
  Dense node_projection;
  Dense edge_part;
  MlpTail tail;
};

/// A node MLP over [v, sum body, sum level...]: one first-layer part per input slot, the bias in
/// slot 0 (v).
struct NodeMlp {
  std::vector<Dense> slots;
  MlpTail tail;
};

struct Block {
  std::vector<int> levels;
  std::vector<EdgeMlp> edge;  // per level of the step
  EdgeMlp body;
  NodeMlp node;
  int body_plan = 0;  // index of the step's body-edge restriction (distinct body_levels)
};

class ParameterReader {
 public:
  explicit ParameterReader(const ModelData& model) : model_(model) {}
  bool has(const std::string& name) const { return model_.parameters.count(name) != 0; }
  const std::vector<float>& get(const std::string& name) {
    auto it = cache_.find(name);
    if (it == cache_.end()) {
      const auto p = model_.parameters.find(name);
      if (p == model_.parameters.end()) {
        throw ModelError(fmt::format("InferenceEngine: parameter '{}' is missing", name));
      }
      it = cache_.emplace(name, p->second.to_f32(name)).first;
    }
    return it->second;
  }

 private:
  const ModelData& model_;
  std::map<std::string, std::vector<float>> cache_;
};

void check_parameters(const ModelData& model) {
  const auto shapes = parameter_shapes(model.config);
  for (const auto& [name, shape] : shapes) {
    const auto it = model.parameters.find(name);
    if (it == model.parameters.end()) {
      throw ModelError(fmt::format("InferenceEngine: parameter '{}' is missing", name));
    }
    if (it->second.dtype != DType::kF32) {
      throw ModelError(fmt::format("InferenceEngine: parameter '{}' is {}, expected F32", name,
                                   dtype_name(it->second.dtype)));
    }
    if (it->second.shape != shape) {
      throw ModelError(fmt::format("InferenceEngine: parameter '{}' has shape [{}], expected [{}]",
                                   name, fmt::join(it->second.shape, ", "),
                                   fmt::join(shape, ", ")));
    }
    if (it->second.bytes.size() != static_cast<size_t>(it->second.numel()) * 4) {
      throw ModelError(fmt::format("InferenceEngine: parameter '{}' has {} bytes for {} floats",
                                   name, it->second.bytes.size(), it->second.numel()));
    }
  }
  for (const auto& item : model.parameters) {
    if (shapes.count(item.first) == 0) {
      throw ModelError(fmt::format("InferenceEngine: unexpected parameter '{}'", item.first));
    }
  }
  const Normalizers& n = model.normalizers;
  if (!n.frozen()) {
    throw ModelError(
        "InferenceEngine: the model's normalisers are not frozen (it was saved during the "
        "warm-up)");
  }
  if (n.node.size() != model.config.node_normalized_features() ||
      n.body_edge.size() != kBodyEdgeFeatures || n.output.size() != 3 ||
      static_cast<int>(n.edge.size()) != model.config.num_levels()) {
    throw ModelError("InferenceEngine: the model's normalisers do not fit its config");
  }
  for (const FeatureNormalizer& e : n.edge) {
    if (e.size() != kEdgeNormalizedFeatures) {
      throw ModelError("InferenceEngine: an edge normaliser does not fit the config");
    }
  }
}

MlpTail read_tail(ParameterReader& p, const std::string& name, int hidden_layers) {
  MlpTail t;
  for (int i = 1; i <= hidden_layers; ++i) {
    const std::vector<float>& w = p.get(fmt::format("{}.linear{}.weight", name, i));
    const std::vector<float>& b = p.get(fmt::format("{}.linear{}.bias", name, i));
    const int out = static_cast<int>(b.size());
    const int in = static_cast<int>(w.size()) / out;
    t.layers.push_back(Dense::build(
        in, out, [&](int j, int k) { return w[static_cast<size_t>(j) * in + k]; }, b.data()));
  }
  if (p.has(name + ".norm.weight")) {
    t.norm_weight = p.get(name + ".norm.weight");
    t.norm_bias = p.get(name + ".norm.bias");
  }
  return t;
}

PlainMlp read_plain(ParameterReader& p, const std::string& name, int hidden_layers) {
  PlainMlp m;
  const std::vector<float>& w = p.get(name + ".linear0.weight");
  const std::vector<float>& b = p.get(name + ".linear0.bias");
  const int out = static_cast<int>(b.size());
  const int in = static_cast<int>(w.size()) / out;
  m.first = Dense::build(
      in, out, [&](int j, int k) { return w[static_cast<size_t>(j) * in + k]; }, b.data());
  m.tail = read_tail(p, name, hidden_layers);
  return m;
}

EdgeMlp read_edge(ParameterReader& p, const std::string& name, int latent, int hidden_layers) {
  EdgeMlp m;
  const std::vector<float>& w = p.get(name + ".linear0.weight");  // [H, 3 latent]
  const std::vector<float>& b = p.get(name + ".linear0.bias");
  const int h = static_cast<int>(b.size()), in = 3 * latent;
  // Rows [0, H): W_dst (columns [0, latent)); rows [H, 2H): W_src (columns [latent, 2 latent)).
  m.node_projection = Dense::build(
      latent, 2 * h,
      [&](int j, int k) {
        return j < h ? w[static_cast<size_t>(j) * in + k]
                     : w[static_cast<size_t>(j - h) * in + latent + k];
      },
      nullptr);
  m.edge_part = Dense::build(
      latent, h, [&](int j, int k) { return w[static_cast<size_t>(j) * in + 2 * latent + k]; },
      b.data());
  m.tail = read_tail(p, name, hidden_layers);
  return m;
}

NodeMlp read_node(ParameterReader& p, const std::string& name, int latent, int slots,
                  int hidden_layers) {
  NodeMlp m;
  const std::vector<float>& w = p.get(name + ".linear0.weight");  // [H, slots latent]
  const std::vector<float>& b = p.get(name + ".linear0.bias");
  const int h = static_cast<int>(b.size()), in = slots * latent;
  for (int s = 0; s < slots; ++s) {
    m.slots.push_back(Dense::build(
        latent, h, [&](int j, int k) { return w[static_cast<size_t>(j) * in + s * latent + k]; },
        s == 0 ? b.data() : nullptr));
  }
  m.tail = read_tail(p, name, hidden_layers);
  return m;
}

// Embedding rows scaled to norm <= 1, as HOOD's max_norm = 1 (same arithmetic as network.cpp).
std::vector<float> renormalised_rows(const std::vector<float>& w, int rows, int cols) {
  std::vector<float> out(w);
  for (int r = 0; r < rows; ++r) {
    float sq = 0;
    for (int c = 0; c < cols; ++c) sq += w[r * cols + c] * w[r * cols + c];
    const float scale = std::min(1.0f / (std::sqrt(sq) + 1e-7f), 1.0f);
    for (int c = 0; c < cols; ++c) out[r * cols + c] = w[r * cols + c] * scale;
  }
  return out;
}

/// The immutable, repacked network.
struct PackedModel {
  NetworkConfig config;
  int latent = 0, hidden = 0, num_levels = 0;
  std::vector<ScheduleStep> steps;
  std::vector<int> used_levels;
  std::vector<float> type_embedding, level_embedding;  // renormalised rows
  PlainMlp node_encoder, body_encoder, decoder;
  std::vector<PlainMlp> edge_encoders;  // per hierarchy level (unused levels: empty)
  std::vector<Block> blocks;
  std::vector<std::vector<int>> body_level_sets;  // distinct ScheduleStep::body_levels
  int max_step_levels = 0;
  float out_mean[3] = {0, 0, 0}, out_std[3] = {1, 1, 1};

  explicit PackedModel(const ModelData& model) : config(model.config) {
    config.validate("InferenceEngine");
    check_parameters(model);
    latent = config.latent_size;
    hidden = config.mlp_hidden_layers;
    num_levels = config.num_levels();
    steps = config.steps();
    used_levels = schedule_levels(steps);
    ParameterReader p(model);
    type_embedding = renormalised_rows(p.get("embedding.node_type.weight"), kNumNodeTypes,
                                       config.node_type_embedding_size);
    level_embedding =
        renormalised_rows(p.get("embedding.level.weight"), num_levels, config.level_embedding_size);
    node_encoder = read_plain(p, "encoder.node", hidden);
    body_encoder = read_plain(p, "encoder.body_edge", hidden);
    decoder = read_plain(p, "decoder", hidden);
    edge_encoders.resize(num_levels);
    for (int l : used_levels) {
      edge_encoders[l] = read_plain(p, fmt::format("encoder.edge{}", l), hidden);
    }
    for (size_t k = 0; k < steps.size(); ++k) {
      Block b;
      b.levels = steps[k].levels;
      const std::string prefix = fmt::format("block{}", k);
      for (int l : b.levels) {
        b.edge.push_back(read_edge(p, fmt::format("{}.edge{}", prefix, l), latent, hidden));
      }
      b.body = read_edge(p, prefix + ".body_edge", latent, hidden);
      b.node =
          read_node(p, prefix + ".node", latent, 2 + static_cast<int>(b.levels.size()), hidden);
      const auto it =
          std::find(body_level_sets.begin(), body_level_sets.end(), steps[k].body_levels);
      b.body_plan = static_cast<int>(it - body_level_sets.begin());
      if (it == body_level_sets.end()) body_level_sets.push_back(steps[k].body_levels);
      max_step_levels = std::max(max_step_levels, static_cast<int>(b.levels.size()));
      blocks.push_back(std::move(b));
    }
    const std::vector<double> mean = model.normalizers.output.mean();
    const std::vector<double> stddev = model.normalizers.output.stddev();
    for (int c = 0; c < 3; ++c) {
      out_mean[c] = static_cast<float>(mean[c]);
      out_std[c] = static_cast<float>(stddev[c]);
    }
  }
};

// ---------------------------------------------------------------------------------------------
// Per-batch plans and buffers.

/// One edge set as a step processes it: edges in receiver order, the latent row of each, the
/// nodes the set touches (projected once, into rows local_* of the projection buffer), and
/// chunks of edges cut at receiver boundaries (the parallel tasks).
struct EdgePlan {
  bool identity = true;        // latent row q is plan edge q (else rows[q])
  std::vector<int> rows;       // latent row of every plan edge (when !identity)
  std::vector<int> senders;    // global node indices, plan order
  std::vector<int> receivers;  // global, non-decreasing
  std::vector<int> local_senders, local_receivers;
  std::vector<int> active;  // global node of every projection row, increasing
  std::vector<int> chunks;  // chunk c: plan edges [chunks[c], chunks[c + 1])
  int size() const { return static_cast<int>(receivers.size()); }
  int num_chunks() const { return static_cast<int>(chunks.size()) - 1; }
};

/// Per-thread scratch of one block: gathered inputs and the MLP's activations.
struct Scratch {
  std::vector<float> input, h1, h2, out;
};

}  // namespace

struct InferenceEngine::Impl {
  const PackedModel model;
  const Normalizers normalizers;
  EngineOptions options;
  bool simd = false;  // AVX2/FMA for the elementwise kernels
  Kernels kernels = Kernels::kPortable;
  ThreadPool pool;
  GraphBuilder builder;
  GraphBatch batch;
  EngineStats stats;
  // Floating-point operations of the current forward (2 per multiply-add), summed by the
  // threads.
  mutable std::atomic<std::int64_t> flops{0};

  void counted_gemm(const Dense& d, int m, const float* a, int lda, float* c, int ldc, Init init,
                    bool relu) const {
    flops.fetch_add(2LL * m * d.in * d.out, std::memory_order_relaxed);
    gemm(d, m, a, lda, c, ldc, init, relu, kernels);
  }

  // Workspace (grows, never shrinks).
  std::vector<float> node_latent;  // N x L
  std::vector<float> sums;         // (1 + max_step_levels) slots x N x L, zero between steps
  bool sums_dirty = true;
  std::vector<float> projection;  // active nodes x 2H
  std::vector<std::vector<float>> level_latent;
  std::vector<float> body_latent;
  std::vector<EdgePlan> level_plans, body_plans;
  std::vector<int> level_perm_scratch, body_perm;  // plan order -> original edge
  std::vector<std::vector<int>> level_perm;
  std::vector<int> counts, local, body_sorted_s, body_sorted_r;
  std::vector<float> accelerations, positions;
  std::vector<Scratch> scratch;
  std::vector<char> slot_used;  // per node-MLP input slot of the current step

  Impl(const ModelData& data, const EngineOptions& opts)
      : model(data),
        normalizers(data.normalizers),
        options(checked(opts)),
        simd(opts.simd && cpu_has_avx2_fma()),
        kernels(!simd                                               ? Kernels::kPortable
                : opts.avx512 && opts.bf16 && cpu_has_avx512_bf16() ? Kernels::kAvx512Bf16
                : opts.avx512 && cpu_has_avx512f()                  ? Kernels::kAvx512
                                                                    : Kernels::kAvx2),
        pool(options.threads),
        builder(data.config) {
    const int width =
        std::max({model.latent, model.config.node_input_size(), kEdgeFeatures, kBodyEdgeFeatures});
    const size_t block = static_cast<size_t>(options.block_rows);
    scratch.resize(options.threads);
    for (Scratch& s : scratch) {
      s.input.resize(block * width);
      s.h1.resize(block * model.latent);
      s.h2.resize(block * model.latent);
      s.out.resize(block * model.latent);
    }
    level_latent.resize(model.num_levels);
    level_plans.resize(model.num_levels);
    level_perm.resize(model.num_levels);
    body_plans.resize(model.body_level_sets.size());
    slot_used.assign(2 + model.max_step_levels, 0);
    stats.threads = options.threads;
    stats.simd = simd;
    stats.avx512 = kernels == Kernels::kAvx512 || kernels == Kernels::kAvx512Bf16;
    stats.bf16 = kernels == Kernels::kAvx512Bf16;
  }

  static EngineOptions checked(EngineOptions o) {
    if (o.threads < 0) {
      throw ModelError(fmt::format("InferenceEngine: threads must be >= 0, got {}", o.threads));
    }
    if (o.threads == 0) o.threads = std::max(1u, std::thread::hardware_concurrency());
    if (o.block_rows < 16) {
      throw ModelError(
          fmt::format("InferenceEngine: block_rows must be >= 16, got {}", o.block_rows));
    }
    return o;
  }

  template <class T>
  void fit(std::vector<T>& v, size_t n) {
    if (n > v.capacity()) ++stats.buffer_growths;
    v.resize(n);
  }

  int blocks_of(int rows) const { return (rows + options.block_rows - 1) / options.block_rows; }

  // ---- validation ----

  static void check_edges(const EdgeArrays& e, int width, int num_nodes, const std::string& what) {
    if (e.receivers.size() != e.senders.size() ||
        e.features.size() != e.senders.size() * static_cast<size_t>(width)) {
      throw ModelError(fmt::format(
          "InferenceEngine: {} has {} senders, {} receivers and {} features ({} per edge)", what,
          e.senders.size(), e.receivers.size(), e.features.size(), width));
    }
    for (size_t i = 0; i < e.senders.size(); ++i) {
      if (e.senders[i] < 0 || e.senders[i] >= num_nodes || e.receivers[i] < 0 ||
          e.receivers[i] >= num_nodes) {
        throw ModelError(fmt::format("InferenceEngine: {} edge {} ({} -> {}) leaves [0, {})", what,
                                     i, e.senders[i], e.receivers[i], num_nodes));
      }
    }
  }

  void validate(const GraphBatch& b) const {
    const int n = b.num_nodes, c = b.num_cloth;
    if (c < 0 || n < c) {
      throw ModelError(fmt::format("InferenceEngine: batch has {} nodes and {} cloth nodes", n, c));
    }
    const int width = model.config.node_continuous_features();
    if (b.node_width != width ||
        b.node_features.size() != static_cast<size_t>(n) * static_cast<size_t>(width) ||
        b.node_type.size() != static_cast<size_t>(n) ||
        b.node_level.size() != static_cast<size_t>(n)) {
      throw ModelError(fmt::format(
          "InferenceEngine: node arrays ({} features {} wide, {} types, {} levels) do not fit {} "
          "nodes of {} features",
          b.node_features.size(), b.node_width, b.node_type.size(), b.node_level.size(), n, width));
    }
    for (int i = 0; i < n; ++i) {
      if (b.node_type[i] < 0 || b.node_type[i] >= kNumNodeTypes || b.node_level[i] < 0 ||
          b.node_level[i] >= model.num_levels) {
        throw ModelError(fmt::format("InferenceEngine: node {} has type {} and level {}", i,
                                     b.node_type[i], b.node_level[i]));
      }
    }
    for (int l : model.used_levels) {
      if (l >= static_cast<int>(b.levels.size())) {
        throw ModelError(fmt::format(
            "InferenceEngine: the batch has {} hierarchy levels, the schedule uses level {}",
            b.levels.size(), l));
      }
      check_edges(b.levels[l], kEdgeFeatures, n, fmt::format("level {}", l));
    }
    check_edges(b.body, kBodyEdgeFeatures, n, "body edges");
    if (b.body.size() % 2 != 0) {
      throw ModelError(
          fmt::format("InferenceEngine: {} body edges, expected pairs", b.body.size()));
    }
    bool restricted = false;
    for (const auto& levels : model.body_level_sets) {
      restricted = restricted || !levels.empty();
      for (int l : levels) {
        if (l >= static_cast<int>(b.on_level.size()) ||
            b.on_level[l].size() < static_cast<size_t>(c)) {
          throw ModelError(fmt::format(
              "InferenceEngine: on_level[{}] is missing or shorter than the {} cloth nodes", l, c));
        }
      }
    }
    if (restricted) {
      for (int p = 0; p < b.num_body_pairs(); ++p) {
        if (b.body.senders[p] >= c) {
          throw ModelError(
              fmt::format("InferenceEngine: body pair {} starts at node {}, not a cloth node", p,
                          b.body.senders[p]));
        }
      }
    }
  }

  // ---- plans ----

  /// Stable counting sort of `count` edges by receiver: perm[q] = original edge of plan edge q.
  void sort_by_receiver(const std::int64_t* receivers, int count, int num_nodes,
                        std::vector<int>* perm) {
    fit(counts, static_cast<size_t>(num_nodes) + 1);
    std::fill(counts.begin(), counts.end(), 0);
    for (int e = 0; e < count; ++e) ++counts[receivers[e] + 1];
    for (int i = 0; i < num_nodes; ++i) counts[i + 1] += counts[i];
    fit(*perm, count);
    for (int e = 0; e < count; ++e) (*perm)[counts[receivers[e]]++] = e;
  }

  /// Local projection rows, active nodes and chunks of a plan whose senders and receivers are set.
  void finish_plan(EdgePlan* plan, int num_nodes) {
    const int count = plan->size();
    fit(local, num_nodes);
    std::fill(local.begin(), local.end(), -1);
    for (int q = 0; q < count; ++q) local[plan->senders[q]] = local[plan->receivers[q]] = -2;
    int active = 0;
    for (int i = 0; i < num_nodes; ++i) active += local[i] == -2 ? 1 : 0;
    fit(plan->active, active);
    active = 0;
    for (int i = 0; i < num_nodes; ++i) {
      if (local[i] == -2) {
        plan->active[active] = i;
        local[i] = active++;
      }
    }
    fit(plan->local_senders, count);
    fit(plan->local_receivers, count);
    for (int q = 0; q < count; ++q) {
      plan->local_senders[q] = local[plan->senders[q]];
      plan->local_receivers[q] = local[plan->receivers[q]];
    }
    // Chunks of about two blocks, extended to the end of their last receiver: fixed by the graph,
    // not by the thread count, so the sums are added in the same order on any number of threads.
    const int target = 2 * options.block_rows;
    fit(plan->chunks, static_cast<size_t>(count / target) + 2);
    int chunks = 0;
    plan->chunks[chunks++] = 0;
    for (int q = 0; q < count;) {
      int end = std::min(q + target, count);
      while (end < count && plan->receivers[end] == plan->receivers[end - 1]) ++end;
      plan->chunks[chunks++] = end;
      q = end;
    }
    plan->chunks.resize(chunks);
  }

  void plan_level(const GraphBatch& b, int l) {
    const EdgeArrays& e = b.levels[l];
    std::vector<int>& perm = level_perm[l];
    sort_by_receiver(e.receivers.data(), e.size(), b.num_nodes, &perm);
    EdgePlan& plan = level_plans[l];
    plan.identity = true;
    fit(plan.senders, e.size());
    fit(plan.receivers, e.size());
    for (int q = 0; q < e.size(); ++q) {
      plan.senders[q] = static_cast<int>(e.senders[perm[q]]);
      plan.receivers[q] = static_cast<int>(e.receivers[perm[q]]);
    }
    finish_plan(&plan, b.num_nodes);
  }

  void plan_body(const GraphBatch& b) {
    const EdgeArrays& e = b.body;
    const int count = e.size(), pairs = b.num_body_pairs();
    sort_by_receiver(e.receivers.data(), count, b.num_nodes, &body_perm);
    for (size_t s = 0; s < model.body_level_sets.size(); ++s) {
      const std::vector<int>& levels = model.body_level_sets[s];
      EdgePlan& plan = body_plans[s];
      plan.identity = levels.empty();
      // The step's body edges: pairs whose cloth node lies on one of its levels
      // (body_pairs_on_levels), both directions, in receiver order.
      int kept = 0;
      fit(plan.rows, count);
      fit(plan.senders, count);
      fit(plan.receivers, count);
      for (int q = 0; q < count; ++q) {
        const int original = body_perm[q];
        const std::int64_t cloth = e.senders[original < pairs ? original : original - pairs];
        bool keep = levels.empty();
        for (int l : levels) keep = keep || b.on_level[l][cloth] != 0;
        if (!keep) continue;
        plan.rows[kept] = q;
        plan.senders[kept] = static_cast<int>(e.senders[original]);
        plan.receivers[kept] = static_cast<int>(e.receivers[original]);
        ++kept;
      }
      plan.rows.resize(kept);
      plan.senders.resize(kept);
      plan.receivers.resize(kept);
      finish_plan(&plan, b.num_nodes);
    }
  }

  // ---- kernels on blocks ----

  /// The MLP after its first layer on m rows of h (ReLU applied), into out (m x tail.out()).
  void run_tail(const MlpTail& t, int m, float* h, float* tmp, float* out) const {
    float* cur = h;
    float* next = tmp;
    for (size_t i = 0; i < t.layers.size(); ++i) {
      const Dense& d = t.layers[i];
      if (i + 1 < t.layers.size()) {
        counted_gemm(d, m, cur, d.in, next, d.out, Init::kBias, true);
        std::swap(cur, next);
      } else {
        counted_gemm(d, m, cur, d.in, out, d.out, Init::kBias, false);
      }
    }
    if (!t.norm_weight.empty()) layer_norm_rows(out, m, t.out(), t.norm_weight, t.norm_bias, simd);
  }

  /// An encoder on `rows` rows whose inputs `fill(first_row, m, input)` writes (m x in).
  template <class Fill>
  void encode(const PlainMlp& mlp, int rows, float* out, Fill&& fill) {
    pool.run(blocks_of(rows), [&](int task, int worker) {
      Scratch& s = scratch[worker];
      const int r0 = task * options.block_rows, m = std::min(options.block_rows, rows - r0);
      fill(r0, m, s.input.data());
      counted_gemm(mlp.first, m, s.input.data(), mlp.first.in, s.h1.data(), mlp.first.out,
                   Init::kBias, true);
      run_tail(mlp.tail, m, s.h1.data(), s.h2.data(),
               out + static_cast<size_t>(r0) * mlp.tail.out());
    });
  }

  /// e <- e + f_e([v_dst, v_src, e]) for every edge of `plan`, the messages summed per receiver
  /// into `sum` (N x L, zero on entry for the receivers).
  void update_edges(const EdgeMlp& mlp, const EdgePlan& plan, float* latent, float* sum) {
    const int lat = model.latent, h = mlp.edge_part.out, h2 = 2 * h;
    const float* v = node_latent.data();
    const int active = static_cast<int>(plan.active.size());
    fit(projection, static_cast<size_t>(active) * h2);
    float* proj = projection.data();
    // Every node the set touches, projected once by [W_dst; W_src].
    pool.run(blocks_of(active), [&](int task, int worker) {
      const int i0 = task * options.block_rows, m = std::min(options.block_rows, active - i0);
      const int* nodes = plan.active.data() + i0;
      const float* a = v + static_cast<size_t>(nodes[0]) * lat;
      if (nodes[m - 1] - nodes[0] != m - 1) {  // not a contiguous range of nodes: gather
        float* g = scratch[worker].input.data();
        for (int i = 0; i < m; ++i) {
          std::memcpy(g + static_cast<size_t>(i) * lat, v + static_cast<size_t>(nodes[i]) * lat,
                      sizeof(float) * lat);
        }
        a = g;
      }
      counted_gemm(mlp.node_projection, m, a, lat, proj + static_cast<size_t>(i0) * h2, h2,
                   Init::kZero, false);
    });
    // Edges in receiver-aligned chunks: gather + edge part + ReLU, the rest of the MLP, then the
    // residual update and the scatter-add while the messages are in cache.
    pool.run(plan.num_chunks(), [&](int chunk, int worker) {
      Scratch& s = scratch[worker];
      for (int q0 = plan.chunks[chunk]; q0 < plan.chunks[chunk + 1]; q0 += options.block_rows) {
        const int m = std::min(options.block_rows, plan.chunks[chunk + 1] - q0);
        const int* rows = plan.identity ? nullptr : plan.rows.data() + q0;
        const float* e = latent + static_cast<size_t>(q0) * lat;
        if (rows != nullptr) {
          float* g = s.input.data();
          for (int i = 0; i < m; ++i) {
            std::memcpy(g + static_cast<size_t>(i) * lat,
                        latent + static_cast<size_t>(rows[i]) * lat, sizeof(float) * lat);
          }
          e = g;
        }
        float* pre = s.h1.data();
        counted_gemm(mlp.edge_part, m, e, lat, pre, h, Init::kBias, false);
        for (int i = 0; i < m; ++i) {
          const float* pd = proj + static_cast<size_t>(plan.local_receivers[q0 + i]) * h2;
          const float* ps = proj + static_cast<size_t>(plan.local_senders[q0 + i]) * h2 + h;
          float* row = pre + static_cast<size_t>(i) * h;
          for (int j = 0; j < h; ++j) row[j] = std::max(row[j] + pd[j] + ps[j], 0.0f);
        }
        float* msg = s.out.data();
        run_tail(mlp.tail, m, pre, s.h2.data(), msg);
        for (int i = 0; i < m; ++i) {
          const float* mi = msg + static_cast<size_t>(i) * lat;
          float* acc = sum + static_cast<size_t>(plan.receivers[q0 + i]) * lat;
          float* ei = latent + static_cast<size_t>(rows != nullptr ? rows[i] : q0 + i) * lat;
          for (int j = 0; j < lat; ++j) {
            acc[j] += mi[j];
            ei[j] += mi[j];
          }
        }
      }
    });
  }

  /// v <- v + f_v([v, sum body, sum level...]) for every node; the slots of `slot_used` are read
  /// and then zeroed (the sums' invariant), the others are zero and skipped.
  void update_nodes(const NodeMlp& mlp, int num_nodes) {
    const int lat = model.latent, h = mlp.slots[0].out;
    const size_t slot_size = static_cast<size_t>(num_nodes) * lat;
    pool.run(blocks_of(num_nodes), [&](int task, int worker) {
      Scratch& s = scratch[worker];
      const int r0 = task * options.block_rows, m = std::min(options.block_rows, num_nodes - r0);
      float* v = node_latent.data() + static_cast<size_t>(r0) * lat;
      float* pre = s.h1.data();
      counted_gemm(mlp.slots[0], m, v, lat, pre, h, Init::kBias, false);
      for (size_t slot = 1; slot < mlp.slots.size(); ++slot) {
        if (!slot_used[slot]) continue;
        float* in = sums.data() + (slot - 1) * slot_size + static_cast<size_t>(r0) * lat;
        counted_gemm(mlp.slots[slot], m, in, lat, pre, h, Init::kAccumulate, false);
        std::memset(in, 0, sizeof(float) * static_cast<size_t>(m) * lat);
      }
      relu_rows(pre, static_cast<size_t>(m) * h);
      float* out = s.out.data();
      run_tail(mlp.tail, m, pre, s.h2.data(), out);
      for (int i = 0; i < m * lat; ++i) v[i] += out[i];
    });
  }

  // ---- the network ----

  const std::vector<float>& forward(const GraphBatch& b) {
    const auto t0 = std::chrono::steady_clock::now();
    validate(b);
    const int n = b.num_nodes, c = b.num_cloth, lat = model.latent;
    const int slots = 1 + model.max_step_levels;
    const size_t slot_size = static_cast<size_t>(n) * lat;
    fit(node_latent, slot_size);
    fit(sums, slots * slot_size);
    if (sums_dirty) std::fill(sums.begin(), sums.end(), 0.0f);
    sums_dirty = true;  // until this forward completes
    fit(accelerations, static_cast<size_t>(c) * 3);
    std::int64_t edges_updated = 0;
    flops.store(0, std::memory_order_relaxed);

    // Node encoder: [velocity, type embedding, level embedding, the other continuous features].
    const int te = model.config.node_type_embedding_size;
    const int le = model.config.level_embedding_size;
    const int node_in = model.config.node_input_size();
    encode(model.node_encoder, n, node_latent.data(), [&](int r0, int m, float* in) {
      for (int i = 0; i < m; ++i) {
        const int node = r0 + i;
        const float* f = b.node_features.data() + static_cast<size_t>(node) * b.node_width;
        float* row = in + static_cast<size_t>(i) * node_in;
        std::copy(f, f + 3, row);
        const float* t = model.type_embedding.data() + b.node_type[node] * te;
        std::copy(t, t + te, row + 3);
        const float* lv = model.level_embedding.data() + b.node_level[node] * le;
        std::copy(lv, lv + le, row + 3 + te);
        std::copy(f + 3, f + b.node_width, row + 3 + te + le);
      }
    });

    // Edge encoders, latents stored in receiver order.
    for (int l : model.used_levels) {
      plan_level(b, l);
      const EdgeArrays& e = b.levels[l];
      fit(level_latent[l], static_cast<size_t>(e.size()) * lat);
      const std::vector<int>& perm = level_perm[l];
      encode(model.edge_encoders[l], e.size(), level_latent[l].data(),
             [&](int r0, int m, float* in) {
               for (int i = 0; i < m; ++i) {
                 const float* f = e.features.data() + static_cast<size_t>(perm[r0 + i]) * 12;
                 std::copy(f, f + kEdgeFeatures, in + static_cast<size_t>(i) * kEdgeFeatures);
               }
             });
    }
    const bool has_body = b.body.size() > 0;
    const bool run_body = has_body || !options.skip_unused;
    if (run_body) {
      plan_body(b);
      fit(body_latent, static_cast<size_t>(b.body.size()) * lat);
      encode(model.body_encoder, b.body.size(), body_latent.data(), [&](int r0, int m, float* in) {
        for (int i = 0; i < m; ++i) {
          const float* f = b.body.features.data() + static_cast<size_t>(body_perm[r0 + i]) * 9;
          std::copy(f, f + kBodyEdgeFeatures, in + static_cast<size_t>(i) * kBodyEdgeFeatures);
        }
      });
    }

    slot_used[0] = 1;
    for (const Block& block : model.blocks) {
      const EdgePlan* body_plan = run_body ? &body_plans[block.body_plan] : nullptr;
      slot_used[1] = body_plan != nullptr && (body_plan->size() > 0 || !options.skip_unused);
      if (slot_used[1]) {
        update_edges(block.body, *body_plan, body_latent.data(), sums.data());
        edges_updated += body_plan->size();
      }
      for (size_t i = 0; i < block.levels.size(); ++i) {
        const int l = block.levels[i];
        const EdgePlan& plan = level_plans[l];
        slot_used[2 + i] = plan.size() > 0 || !options.skip_unused;
        if (!slot_used[2 + i]) continue;
        update_edges(block.edge[i], plan, level_latent[l].data(),
                     sums.data() + (1 + i) * slot_size);
        edges_updated += plan.size();
      }
      for (size_t i = block.levels.size(); i < static_cast<size_t>(model.max_step_levels); ++i) {
        slot_used[2 + i] = 0;
      }
      update_nodes(block.node, n);
    }

    // Decoder on the cloth nodes, de-standardised.
    const PlainMlp& dec = model.decoder;
    pool.run(blocks_of(c), [&](int task, int worker) {
      Scratch& s = scratch[worker];
      const int r0 = task * options.block_rows, m = std::min(options.block_rows, c - r0);
      counted_gemm(dec.first, m, node_latent.data() + static_cast<size_t>(r0) * lat, lat,
                   s.h1.data(), dec.first.out, Init::kBias, true);
      run_tail(dec.tail, m, s.h1.data(), s.h2.data(), s.out.data());
      for (int i = 0; i < m; ++i) {
        for (int k = 0; k < 3; ++k) {
          accelerations[static_cast<size_t>(r0 + i) * 3 + k] =
              s.out[static_cast<size_t>(i) * 3 + k] * model.out_std[k] + model.out_mean[k];
        }
      }
    });
    sums_dirty = false;

    stats.steps += 1;
    stats.last_forward_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    stats.num_nodes = n;
    stats.num_cloth = c;
    stats.edges_updated = edges_updated;
    stats.last_forward_flops = flops.load(std::memory_order_relaxed);
    stats.body_skipped = !run_body;
    stats.buffer_bytes = buffer_bytes();
    return accelerations;
  }

  std::size_t buffer_bytes() const {
    std::size_t bytes = 0;
    const auto add = [&](const auto& v) { bytes += v.capacity() * sizeof(v[0]); };
    add(node_latent);
    add(sums);
    add(projection);
    add(body_latent);
    add(body_perm);
    add(counts);
    add(local);
    add(accelerations);
    add(positions);
    for (const auto& v : level_latent) add(v);
    for (const auto& v : level_perm) add(v);
    for (const auto* plans : {&level_plans, &body_plans}) {
      for (const EdgePlan& p : *plans) {
        add(p.rows);
        add(p.senders);
        add(p.receivers);
        add(p.local_senders);
        add(p.local_receivers);
        add(p.active);
        add(p.chunks);
      }
    }
    for (const Scratch& s : scratch) {
      add(s.input);
      add(s.h1);
      add(s.h2);
      add(s.out);
    }
    return bytes;
  }
};

InferenceEngine::InferenceEngine(const ModelData& model, const EngineOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {}

InferenceEngine::~InferenceEngine() = default;

const std::vector<float>& InferenceEngine::forward(const GraphBatch& normalised) {
  return impl_->forward(normalised);
}

void InferenceEngine::integrate(const GraphBatch& b, const std::vector<float>& a,
                                std::vector<float>* out) {
  const size_t size = static_cast<size_t>(b.num_cloth) * 3;
  if (a.size() != size || b.x_curr.size() != size || b.x_prev.size() != size ||
      b.pin_target.size() != size || b.pinned.size() != static_cast<size_t>(b.num_cloth)) {
    throw ModelError(fmt::format(
        "InferenceEngine::integrate: arrays do not fit the batch's {} cloth nodes", b.num_cloth));
  }
  out->resize(size);
  for (int i = 0; i < b.num_cloth; ++i) {
    for (int k = 0; k < 3; ++k) {
      const size_t j = static_cast<size_t>(i) * 3 + k;
      // Same operation order as integrate() in network.cpp: (2 x_t - x_{t-1}) + a.
      (*out)[j] = b.pinned[i] != 0 ? b.pin_target[j] : 2.0f * b.x_curr[j] - b.x_prev[j] + a[j];
    }
  }
}

void InferenceEngine::predict(const std::vector<GarmentStepInput>& inputs,
                              std::vector<Points>* out) {
  Impl& im = *impl_;
  im.builder.begin(&im.batch);
  for (const GarmentStepInput& in : inputs) im.builder.add(in, &im.batch);
  im.builder.finish(&im.batch);
  normalize_batch(im.normalizers, &im.batch);
  const std::vector<float>& a = im.forward(im.batch);
  if (im.positions.capacity() < a.size()) ++im.stats.buffer_growths;
  integrate(im.batch, a, &im.positions);
  im.stats.buffer_bytes = im.buffer_bytes();
  if (out->size() != inputs.size()) out->resize(inputs.size());
  for (int g = 0; g < im.batch.num_garments(); ++g) {
    const int offset = im.batch.cloth_offset[g], count = im.batch.cloth_offset[g + 1] - offset;
    Points& x = (*out)[g];
    if (x.rows() != count) x.resize(count, 3);
    for (int i = 0; i < count; ++i) {
      for (int k = 0; k < 3; ++k) {
        x(i, k) = static_cast<double>(im.positions[static_cast<size_t>(offset + i) * 3 + k]);
      }
    }
  }
}

std::string describe_kernels(const EngineStats& stats) {
  if (stats.bf16) return "bfloat16 AVX512_BF16";
  if (stats.avx512) return "float32 AVX-512";
  return stats.simd ? "float32 AVX2" : "float32 portable";
}

bool InferenceEngine::bf16_available() { return cpu_has_avx512_bf16(); }

const GraphBatch& InferenceEngine::last_batch() const { return impl_->batch; }
const EngineStats& InferenceEngine::stats() const { return impl_->stats; }
const NetworkConfig& InferenceEngine::config() const { return impl_->model.config; }

}  // namespace hood_cloth
