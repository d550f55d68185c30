// Feature standardisation with statistics collected over the first training iterations, then
// frozen and stored with the model (method doc section 1). Sums are kept in double so that the
// statistics of millions of rows stay exact enough.
#pragma once

#include <cstdint>
#include <vector>

#include "hood_cloth/model/network_config.h"

namespace hood_cloth {

/// Running mean and standard deviation of `size` feature columns; standardises rows with them.
class FeatureNormalizer {
 public:
  /// Smallest standard deviation used (HOOD's std_epsilon).
  static constexpr double kStdEpsilon = 1e-8;
  /// A column whose standard deviation is at most this fraction of its mean's magnitude (or
  /// exactly 0) did not vary while accumulated: its std is taken as 1, so it is only centred.
  /// Clamping it to kStdEpsilon instead would blow any later different value up by 1e8 (dt when
  /// every warm-up step settled, velocities when all started at rest), and whether the computed
  /// variance is 0 or rounding noise depends on the summation order.
  static constexpr double kConstantRelative = 1e-6;

  FeatureNormalizer() = default;
  /// A normaliser of `size` columns (>= 1) with no statistics (mean 0, std 1 until accumulated).
  /// Throws ModelError when size < 1.
  explicit FeatureNormalizer(int size);
  /// Restores a normaliser from its sums (what sum(), sum_squares(), count() return). Throws
  /// ModelError when the sizes differ from `size` or count is negative or not finite.
  static FeatureNormalizer from_sums(int size, double count, std::vector<double> sum,
                                     std::vector<double> sum_squares, bool frozen);

  /// Adds the first size() columns of `num_rows` rows, `stride` floats apart, starting at
  /// `rows`. Throws ModelError when frozen or stride < size().
  void accumulate(const float* rows, std::int64_t num_rows, int stride);
  /// Standardises the first size() columns of each row in place: (x - mean) / std.
  void normalize(float* rows, std::int64_t num_rows, int stride) const;
  /// Stops accumulation for good (accumulate() then throws).
  void freeze() { frozen_ = true; }
  /// Whether freeze() was called.
  bool frozen() const { return frozen_; }

  /// Number of columns.
  int size() const { return static_cast<int>(sum_.size()); }
  /// Rows accumulated so far, and the per-column sums of values and squared values.
  double count() const { return count_; }
  const std::vector<double>& sum() const { return sum_; }
  const std::vector<double>& sum_squares() const { return sum_squares_; }
  /// Mean of each column (0 before any row).
  std::vector<double> mean() const;
  /// Standard deviation of each column, at least kStdEpsilon (1 before any row).
  std::vector<double> stddev() const;

 private:
  std::vector<double> sum_, sum_squares_;
  double count_ = 0;
  bool frozen_ = false;
  std::vector<float> mean_f_, inv_std_f_;  // what normalize() applies
  void update_cache();
};

/// Every normaliser of a network: node features, the garment edges of every hierarchy level
/// (each level has its own: coarse edges are longer than mesh edges), body edges, and the output
/// accelerations.
struct Normalizers {
  FeatureNormalizer node{kNodeNormalizedFeatures};
  std::vector<FeatureNormalizer> edge;  ///< one per hierarchy level (fine first)
  FeatureNormalizer body_edge{kBodyEdgeFeatures};
  FeatureNormalizer output{3};

  /// Empty normalisers for a network of `config` (config.num_levels() edge normalisers).
  static Normalizers for_config(const NetworkConfig& config);
  /// Freezes all of them.
  void freeze();
  /// Whether all of them are frozen.
  bool frozen() const;
};

}  // namespace hood_cloth
