#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {
namespace {

// Cell coordinates are clamped to +-2^40 so the cast to long is always defined; points that far
// out (2^40 cells) all share one cell column, which is still correct, just slower.
constexpr double kMaxCell = 1099511627776.0;

}  // namespace

PointGrid::PointGrid(const Points& points, double cell_size)
    : cell_size_(cell_size), points_(points) {
  if (!(cell_size > 0) || !std::isfinite(cell_size)) {
    throw Error(fmt::format("PointGrid: cell_size {} must be positive and finite", cell_size));
  }
  if (!points_.allFinite()) throw Error("PointGrid: point positions are not finite");
  // About two buckets per point keeps collisions rare without a large table.
  table_size_ = 1;
  while (table_size_ < 2 * static_cast<std::size_t>(points_.rows())) table_size_ <<= 1;
  cell_start_.resize(table_size_ + 1);
  cell_points_.resize(points_.rows());
  point_cell_.resize(points_.rows());
  rebuild();
}

void PointGrid::update(const Points& points) {
  if (points.rows() != points_.rows()) {
    throw Error(fmt::format("PointGrid::update: got {} points, the grid was built for {}",
                            points.rows(), points_.rows()));
  }
  if (!points.allFinite()) throw Error("PointGrid::update: point positions are not finite");
  points_ = points;  // same size: Eigen copies in place
  rebuild();
}

long PointGrid::cell_coord(double x) const {
  return static_cast<long>(std::clamp(std::floor(x / cell_size_), -kMaxCell, kMaxCell));
}

std::uint64_t PointGrid::hash_cell(long ix, long iy, long iz) const {
  // Large odd multipliers (Teschner et al. 2003 primes widened) then a 64-bit finaliser mix, so
  // neighbouring cells land in unrelated buckets.
  std::uint64_t h = static_cast<std::uint64_t>(ix) * 73856093ULL ^
                    static_cast<std::uint64_t>(iy) * 19349663ULL ^
                    static_cast<std::uint64_t>(iz) * 83492791ULL;
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  return h & (table_size_ - 1);
}

void PointGrid::rebuild() {
  // Counting sort of the points by bucket into CSR form; every buffer keeps its size.
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  const int n = num_points();
  for (int i = 0; i < n; ++i) {
    const std::uint64_t b =
        hash_cell(cell_coord(points_(i, 0)), cell_coord(points_(i, 1)), cell_coord(points_(i, 2)));
    point_cell_[i] = b;
    ++cell_start_[b + 1];
  }
  for (std::size_t b = 0; b < table_size_; ++b) cell_start_[b + 1] += cell_start_[b];
  // Fill each bucket back to front, walking the points backwards, so buckets list ascending
  // indices without a cursor array; cell_start_[b] ends at the bucket's first slot.
  for (std::size_t b = 0; b < table_size_; ++b) cell_start_[b] = cell_start_[b + 1];
  for (int i = n - 1; i >= 0; --i) cell_points_[--cell_start_[point_cell_[i]]] = i;
}

int PointGrid::nearest_brute(const Vec3& query, double radius2, double* best_d2) const {
  int best = -1;
  for (int i = 0; i < num_points(); ++i) {
    const double d2 = (points_.row(i).transpose() - query).squaredNorm();
    if (d2 <= radius2 && (best < 0 || d2 < *best_d2)) {
      best = i;
      *best_d2 = d2;
    }
  }
  return best;
}

int PointGrid::nearest(const Vec3& query, double radius, double* distance) const {
  if (!query.allFinite()) throw Error("PointGrid::nearest: query point is not finite");
  if (!(radius >= 0)) {
    throw Error(fmt::format("PointGrid::nearest: radius {} must be >= 0", radius));
  }
  if (num_points() == 0) return -1;
  const double radius2 = radius * radius;
  double best_d2 = radius2;
  int best = -1;
  long lo[3], hi[3];
  double cells = 1;
  for (int k = 0; k < 3; ++k) {
    lo[k] = cell_coord(query[k] - radius);
    hi[k] = cell_coord(query[k] + radius);
    cells *= static_cast<double>(hi[k] - lo[k] + 1);
  }
  if (cells > static_cast<double>(table_size_)) {
    // A radius spanning more cells than there are buckets: scanning every point is cheaper.
    best = nearest_brute(query, radius2, &best_d2);
  } else {
    for (long ix = lo[0]; ix <= hi[0]; ++ix) {
      for (long iy = lo[1]; iy <= hi[1]; ++iy) {
        for (long iz = lo[2]; iz <= hi[2]; ++iz) {
          // Buckets may mix cells (hash collisions) and a bucket may come up twice: the exact
          // distance test below makes both harmless.
          const std::uint64_t b = hash_cell(ix, iy, iz);
          for (int k = cell_start_[b]; k < cell_start_[b + 1]; ++k) {
            const int i = cell_points_[k];
            const double d2 = (points_.row(i).transpose() - query).squaredNorm();
            if (d2 > radius2) continue;
            if (best < 0 || d2 < best_d2 || (d2 == best_d2 && i < best)) {
              best = i;
              best_d2 = d2;
            }
          }
        }
      }
    }
  }
  if (best >= 0 && distance != nullptr) *distance = std::sqrt(best_d2);
  return best;
}

}  // namespace hood_cloth
