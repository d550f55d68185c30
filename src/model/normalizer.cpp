#include "hood_cloth/model/normalizer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hood_cloth {

FeatureNormalizer::FeatureNormalizer(int size) {
  if (size < 1) throw ModelError(fmt::format("FeatureNormalizer: size must be >= 1, got {}", size));
  sum_.assign(size, 0.0);
  sum_squares_.assign(size, 0.0);
  update_cache();
}

FeatureNormalizer FeatureNormalizer::from_sums(int size, double count, std::vector<double> sum,
                                               std::vector<double> sum_squares, bool frozen) {
  if (size < 1 || static_cast<int>(sum.size()) != size ||
      static_cast<int>(sum_squares.size()) != size) {
    throw ModelError(fmt::format(
        "FeatureNormalizer::from_sums: expected {} columns, got {} sums and {} squared sums", size,
        sum.size(), sum_squares.size()));
  }
  if (!std::isfinite(count) || count < 0.0) {
    throw ModelError(
        fmt::format("FeatureNormalizer::from_sums: count must be finite and >= 0, got {}", count));
  }
  FeatureNormalizer n;
  n.sum_ = std::move(sum);
  n.sum_squares_ = std::move(sum_squares);
  n.count_ = count;
  n.frozen_ = frozen;
  n.update_cache();
  return n;
}

void FeatureNormalizer::accumulate(const float* rows, std::int64_t num_rows, int stride) {
  if (frozen_) throw ModelError("FeatureNormalizer::accumulate: the statistics are frozen");
  const int n = size();
  if (stride < n) {
    throw ModelError(
        fmt::format("FeatureNormalizer::accumulate: stride {} < {} columns", stride, n));
  }
  for (std::int64_t r = 0; r < num_rows; ++r) {
    const float* row = rows + r * stride;
    for (int c = 0; c < n; ++c) {
      const double v = row[c];
      sum_[c] += v;
      sum_squares_[c] += v * v;
    }
  }
  count_ += static_cast<double>(num_rows);
  update_cache();
}

std::vector<double> FeatureNormalizer::mean() const {
  std::vector<double> m(sum_.size(), 0.0);
  const double safe = std::max(count_, 1.0);
  for (size_t c = 0; c < m.size(); ++c) m[c] = sum_[c] / safe;
  return m;
}

std::vector<double> FeatureNormalizer::stddev() const {
  std::vector<double> s(sum_.size(), 1.0);
  if (count_ <= 0.0) return s;
  const std::vector<double> m = mean();
  for (size_t c = 0; c < s.size(); ++c) {
    const double std = std::sqrt(std::max(sum_squares_[c] / count_ - m[c] * m[c], 0.0));
    const bool constant = std <= kConstantRelative * std::abs(m[c]) || std == 0.0;
    s[c] = constant ? 1.0 : std::max(std, kStdEpsilon);
  }
  return s;
}

void FeatureNormalizer::normalize(float* rows, std::int64_t num_rows, int stride) const {
  const int n = size();
  for (std::int64_t r = 0; r < num_rows; ++r) {
    float* row = rows + r * stride;
    for (int c = 0; c < n; ++c) row[c] = (row[c] - mean_f_[c]) * inv_std_f_[c];
  }
}

void FeatureNormalizer::update_cache() {
  const std::vector<double> m = mean(), s = stddev();
  mean_f_.resize(m.size());
  inv_std_f_.resize(m.size());
  for (size_t c = 0; c < m.size(); ++c) {
    mean_f_[c] = static_cast<float>(m[c]);
    inv_std_f_[c] = static_cast<float>(1.0 / s[c]);
  }
}

Normalizers Normalizers::for_config(const NetworkConfig& config) {
  Normalizers n;
  n.node = FeatureNormalizer(config.node_normalized_features());
  n.edge.assign(config.num_levels(), FeatureNormalizer(kEdgeNormalizedFeatures));
  return n;
}

void Normalizers::freeze() {
  node.freeze();
  for (FeatureNormalizer& e : edge) e.freeze();
  body_edge.freeze();
  output.freeze();
}

bool Normalizers::frozen() const {
  return node.frozen() && body_edge.frozen() && output.frozen() &&
         std::all_of(edge.begin(), edge.end(),
                     [](const FeatureNormalizer& e) { return e.frozen(); });
}

}  // namespace hood_cloth
