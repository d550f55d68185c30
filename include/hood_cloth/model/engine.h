// A lean float32 inference engine for a trained HOOD network (no libtorch): the same network as
// the libtorch HoodNetwork (method doc section 3, model_file.h for the weights), run on the CPU
// with fused, blocked kernels and preallocated buffers.
//
// Design (as MuJoCo separates mjModel from mjData): the engine holds an immutable model - the
// weights repacked once for the kernels (each first layer of an edge MLP split into its v_dst,
// v_src and e parts, each node MLP's first layer split per input slot) - and a workspace of
// buffers that grow to the largest graph seen and are then reused, so a step at a size seen
// before allocates nothing. Per message-passing step and edge set: every node that an edge of the
// set touches is projected once by [W_dst; W_src]; then, in blocks of edges sorted by receiver,
// the per-edge part is gathered, the rest of the MLP and the LayerNorm run as small GEMMs, and
// the messages are added to the edge latents and to their receivers' sums in the same pass.
// Blocks of edges are cut at receiver boundaries, so threads never write the same node and the
// result does not depend on the thread count.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/model/graph_inputs.h"
#include "hood_cloth/model/model_file.h"

namespace hood_cloth {

/// How the engine runs.
struct EngineOptions {
  /// Worker threads, the calling thread included (>= 1; 0: std::thread::hardware_concurrency()).
  int threads = 1;
  /// Rows (nodes or edges) per GEMM block (>= 16): a block's activations stay in cache.
  int block_rows = 256;
  /// Skip what a batch does not need: with no body edges in a step, the body-edge MLP and the
  /// body slot of the node MLP are not run (the result is identical to running them on zero
  /// edges). false runs everything, for testing that identity.
  bool skip_unused = true;
  /// Use the AVX2/FMA kernels when the CPU has them (else portable Eigen kernels).
  bool simd = true;
  /// With simd: the matrix products on AVX-512 kernels when the CPU has AVX512F (else AVX2/FMA).
  /// The same bits as AVX2 (the same fused multiply-adds in the same order); false keeps AVX2,
  /// to compare.
  bool avx512 = true;
  /// With simd and avx512: the matrix products on AVX512_BF16 dot products where the CPU has
  /// them (each layer's input and weights rounded to bfloat16, sums in float32; else the float32
  /// kernels, see EngineStats::bf16). About twice the matrix throughput, not the float32 bits:
  /// accelerations move by ~1.5e-2 of their largest value at HOOD's size (bench_engine's
  /// bf16_deviation; the tests bound a small network at 1e-2). Off by default: the parity with
  /// libtorch (1e-4) holds for float32 only.
  bool bf16 = false;
};

/// What the last step did and what the engine holds.
struct EngineStats {
  std::int64_t steps = 0;          ///< forward() calls completed
  double last_forward_ms = 0;      ///< wall time of the last forward(), ms
  int num_nodes = 0;               ///< nodes of the last batch (cloth + body)
  int num_cloth = 0;               ///< cloth nodes of the last batch
  std::int64_t edges_updated = 0;  ///< directed edge MLP evaluations of the last forward()
  /// Floating-point operations of the last forward()'s matrix products (2 per multiply-add;
  /// the elementwise work - ReLU, LayerNorm, gathers - is not counted).
  std::int64_t last_forward_flops = 0;
  bool body_skipped = false;  ///< the last forward() skipped the body encoder (no body edges)
  /// Times a workspace buffer had to grow (allocate); constant once every size has been seen.
  std::int64_t buffer_growths = 0;
  std::size_t buffer_bytes = 0;  ///< capacity of the workspace buffers, bytes
  int threads = 1;               ///< threads in use
  bool simd = false;             ///< whether the AVX2/FMA kernels are in use
  bool avx512 = false;           ///< whether the matrix products run on the AVX-512 kernels
  bool bf16 = false;             ///< whether they run on the AVX512_BF16 kernels
};

/// The matrix kernels an engine runs, for logs: "float32 AVX-512", "bfloat16 AVX512_BF16",
/// "float32 AVX2" or "float32 portable".
std::string describe_kernels(const EngineStats& stats);

/// Runs a trained HOOD network on garment batches. Not thread-safe: one engine per caller (it
/// uses its own threads inside a call).
class InferenceEngine {
 public:
  /// Repacks the weights of `model` and starts options.threads - 1 worker threads. Throws
  /// ModelError when the config is invalid, a parameter is missing, extra, not F32 or misshapen
  /// (parameter_shapes()), a normaliser does not fit the config, or the normalisers are not
  /// frozen (a model saved during the warm-up); and on invalid options (threads < 0,
  /// block_rows < 16).
  InferenceEngine(const ModelData& model, const EngineOptions& options = {});
  ~InferenceEngine();
  InferenceEngine(const InferenceEngine&) = delete;
  InferenceEngine& operator=(const InferenceEngine&) = delete;

  /// Next positions (m, world frame of the inputs) of every garment of `inputs`, predicted as one
  /// batch, as NetworkPredictor::predict() does: graph building (GraphBuilder), normalisation,
  /// forward(), integration x_{t+1} = 2 x_t - x_{t-1} + a with pinned rows at their targets.
  /// `out` gets one N_i x 3 array per input; arrays of the right size are reused (no
  /// allocation). Throws ModelError on invalid inputs (see GraphBuilder::add()).
  void predict(const std::vector<GarmentStepInput>& inputs, std::vector<Points>* out);

  /// The network on one normalised batch (normalize_batch() applied; layout in graph_inputs.h):
  /// the de-standardised acceleration of every cloth node, num_cloth x 3 floats row-major, m per
  /// frame^2, same frame as the batch's positions. The array lives in the engine and is
  /// overwritten by the next call. Throws ModelError when the batch does not fit the model:
  /// array sizes disagreeing with num_nodes / num_cloth / the feature widths, a hierarchy level
  /// the schedule uses missing, an odd body-edge count, or a node index out of range.
  const std::vector<float>& forward(const GraphBatch& normalised);

  /// Positions after integrating `accelerations` (num_cloth x 3, m per frame^2) on `batch`:
  /// x_{t+1} = 2 x_t - x_{t-1} + a, pinned rows at pin_target; num_cloth x 3 floats row-major
  /// (m) into `out` (resized). Throws ModelError when the sizes disagree.
  static void integrate(const GraphBatch& batch, const std::vector<float>& accelerations,
                        std::vector<float>* out);

  /// Whether this CPU runs the BF16 kernels (AVX512F, AVX512BW, AVX512VL and AVX512_BF16):
  /// where it does not, EngineOptions::bf16 falls back to float32.
  static bool bf16_available();

  /// The batch predict() built and normalised last (its features are normalised).
  const GraphBatch& last_batch() const;
  /// Statistics of the last call and of the workspace.
  const EngineStats& stats() const;
  /// The model's network configuration.
  const NetworkConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hood_cloth
