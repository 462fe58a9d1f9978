#include "step/spatial_grid.h"

#include <algorithm>
#include <cmath>

namespace ecaso {
namespace {

// Cell indices are clamped far inside int64; clamping never separates two nearby points (it
// only merges distant cells), so the candidate set stays a superset.
constexpr double kCellLimit = 4.0e15;

}  // namespace

std::int64_t UniformGrid::CellOf(double coordinate) const {
  return static_cast<std::int64_t>(std::clamp(std::floor(coordinate / cell_size_), -kCellLimit, kCellLimit));
}

std::size_t UniformGrid::Bucket(std::int64_t cx, std::int64_t cy) const {
  // Two large odd multipliers mix the cell coordinates; collisions only add candidates, which
  // the exact cell comparison in ForEachNear() filters out.
  const std::uint64_t h = static_cast<std::uint64_t>(cx) * 0x9E3779B97F4A7C15ULL ^
                          static_cast<std::uint64_t>(cy) * 0xC2B2AE3D27D4EB4FULL;
  return static_cast<std::size_t>((h ^ (h >> 29)) & mask_);
}

void UniformGrid::Build(const std::vector<Vec2>& points, double cell_size) {
  points_ = &points;
  cell_size_ = cell_size;
  const std::size_t n = points.size();
  std::size_t buckets = 16;
  while (buckets < 2 * n) buckets *= 2;
  mask_ = buckets - 1;
  cell_x_.resize(n);
  cell_y_.resize(n);
  bucket_start_.assign(buckets + 1, 0);
  entries_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_x_[i] = CellOf(points[i].x());
    cell_y_[i] = CellOf(points[i].y());
    ++bucket_start_[Bucket(cell_x_[i], cell_y_[i]) + 1];
  }
  for (std::size_t b = 0; b < buckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
  // Filling in index order keeps each bucket's entries ascending.
  scratch_.assign(bucket_start_.begin(), bucket_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t b = Bucket(cell_x_[i], cell_y_[i]);
    entries_[static_cast<std::size_t>(scratch_[b]++)] = static_cast<int>(i);
  }
}

void UniformGrid::PairsWithin(double radius, std::vector<IndexPair>& pairs) const {
  pairs.clear();
  if (points_ == nullptr) return;
  const std::vector<Vec2>& points = *points_;
  const double radius2 = radius * radius;
  std::vector<int>& partners = scratch_;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    partners.clear();
    ForEachNear(points[i], [&](int j) {
      if (j > i && (points[i] - points[j]).squaredNorm() <= radius2) partners.push_back(j);
    });
    std::sort(partners.begin(), partners.end());
    for (int j : partners) pairs.emplace_back(i, j);
  }
}

std::vector<IndexPair> PairsWithin(const std::vector<Vec2>& points, double radius) {
  UniformGrid grid;
  grid.Build(points, radius);
  std::vector<IndexPair> pairs;
  grid.PairsWithin(radius, pairs);
  return pairs;
}

}  // namespace ecaso
