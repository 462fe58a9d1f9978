// A uniform grid (spatial hash) over 2-D points: the pairs within a radius in O(K) for points
// spread at bounded density, instead of the K (K - 1) / 2 distances of a double loop.
// Units: whatever the points use (m in the engine).
#pragma once

#include "ecaso/scenario.h"

#include <cstdint>
#include <utility>
#include <vector>

namespace ecaso {

/// A pair of point indices, first < second.
using IndexPair = std::pair<int, int>;

/// Points hashed into square cells of side `cell_size`. Build() reuses the workspace, so a
/// grid rebuilt every step allocates only when the point count grows.
class UniformGrid {
 public:
  /// Hashes `points` (finite) into cells of side `cell_size` (> 0). Previous contents are dropped.
  void Build(const std::vector<Vec2>& points, double cell_size);

  /// Every pair (i, j), i < j, with |points[i] - points[j]| <= radius, sorted by (i, j), into
  /// `pairs` (cleared first). Requires radius <= the cell size given to Build().
  void PairsWithin(double radius, std::vector<IndexPair>& pairs) const;

  /// Calls visit(j) once for every built point j in the 3 x 3 cells around `p`: a superset of
  /// the points within one cell size of `p`, in no particular order.
  template <typename Visit>
  void ForEachNear(const Vec2& p, Visit&& visit) const {
    if (points_ == nullptr || points_->empty()) return;
    const std::int64_t cx = CellOf(p.x()), cy = CellOf(p.y());
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const std::size_t bucket = Bucket(cx + dx, cy + dy);
        for (std::uint32_t e = bucket_start_[bucket]; e < bucket_start_[bucket + 1]; ++e) {
          const int j = entries_[e];
          if (cell_x_[j] == cx + dx && cell_y_[j] == cy + dy) visit(j);
        }
      }
  }

 private:
  std::int64_t CellOf(double coordinate) const;
  std::size_t Bucket(std::int64_t cx, std::int64_t cy) const;

  const std::vector<Vec2>* points_ = nullptr;
  double cell_size_ = 1.0;
  std::size_t mask_ = 0;                     // bucket count - 1 (a power of two)
  std::vector<std::int64_t> cell_x_, cell_y_;  // per point
  std::vector<std::uint32_t> bucket_start_;  // CSR offsets, bucket count + 1
  std::vector<int> entries_;                 // point indices grouped by bucket
  mutable std::vector<int> scratch_;
};

/// Every pair (i, j), i < j, with |points[i] - points[j]| <= radius (> 0), sorted by (i, j).
/// The same pairs, in the same order, as the double loop over i < j.
std::vector<IndexPair> PairsWithin(const std::vector<Vec2>& points, double radius);

}  // namespace ecaso
