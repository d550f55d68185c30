// Small helpers of the tables and result files the measuring tools write (hood_peers,
// hood_stress).
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth::report {

/// The median of `values` (the mean of the two middle ones for an even count); NaN when empty.
inline double median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

/// `value` with `digits` decimals for a table; "-" when not finite.
inline std::string fixed(double value, int digits) {
  return std::isfinite(value) ? fmt::format("{:.{}f}", value, digits) : std::string("-");
}

/// `value` as a JSON number; null when not finite (JSON has no NaN).
inline nlohmann::json number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
}

/// Writes `text` to the file `prefix + extension`, creating the prefix's folder. Throws Error
/// naming `tool` and the file when it cannot be written.
inline void write_output(const std::string& prefix, const std::string& extension,
                         const std::string& text, const std::string& tool) {
  const std::filesystem::path path(prefix + extension);
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  std::ofstream out(path);
  out << text;
  if (!out) throw Error(fmt::format("{}: cannot write {}", tool, path.string()));
}

}  // namespace hood_cloth::report
