// The scenario's obstacles as the controller and the world query them: every boundary feature
// (a polygon's edges, holes' included, and each circle) in one Boost.Geometry R-tree, so that a
// query near a point costs O(log n + found) whatever the number of obstacles.
#pragma once

#include "ecaso/scenario.h"

#include <limits>
#include <memory>
#include <vector>

namespace ecaso::internal {

/// A 3D obstacle is a prism: its polygon or circle between its lower and upper limit, unbounded
/// below or above where a limit is absent (docs/method.md, "Prisms in 3D").
inline double PrismLow(const Obstacle& o) { return o.lower.value_or(-std::numeric_limits<double>::infinity()); }
inline double PrismHigh(const Obstacle& o) { return o.upper.value_or(std::numeric_limits<double>::infinity()); }

/// The prisms a UAV cannot pass over or under inside the band: the top plus `vertical_margin`
/// above the ceiling and the bottom less it below the floor (each grown by the buffer). Routes
/// in 3D go round these only; the others are passed by altitude.
std::vector<Obstacle> RoutedPrisms(const std::vector<Obstacle>& obstacles, const AltitudeBand& band, double vertical_margin);

class ObstacleMap {
 public:
  ObstacleMap();
  /// Requires obstacles that Validate() accepts.
  explicit ObstacleMap(const std::vector<Obstacle>& obstacles);
  ~ObstacleMap();
  ObstacleMap(ObstacleMap&&) noexcept;
  ObstacleMap& operator=(ObstacleMap&&) noexcept;

  int size() const;
  bool empty() const { return size() == 0; }
  const Obstacle& obstacle(int k) const;

  /// A boundary feature near a point.
  struct Nearby {
    int obstacle = 0;
    int feature = 0;             ///< edge index within the obstacle (outer ring first, then holes); 0 for a circle
    Vec2 nearest = Vec2::Zero();  ///< the feature's point nearest the query point
    double distance = 0.0;       ///< |p - nearest|, m
  };
  /// Every feature within `range` of p (distance <= range), in (obstacle, feature) order; `out` is
  /// cleared first and keeps its capacity.
  void Near(const Vec2& p, double range, std::vector<Nearby>& out) const;

  /// Signed distance from p to obstacle k's region, buffer not included: negative inside, m.
  double SignedDistance(int k, const Vec2& p) const;
  /// Least over the segment [a, b] of the signed distance to obstacle k's region, m: the least of
  /// the ends' signed distances, and at most 0 when the segment crosses the region.
  double SegmentClearance(int k, const Vec2& a, const Vec2& b) const;
  /// 3D: the least over the chord from (a, za) to (b, zb) of max(h, v), h the signed distance to
  /// obstacle k's region less `grow`, v how far the altitude lies outside [low - grow, high + grow]
  /// (negative inside): below 0 exactly when a body of `grow` touches the prism {region} x
  /// [low, high] grown by `grow` across and up and down. Without finite limits, the 2D
  /// SegmentClearance less grow. Bisection on the level (the altitude's excess is convex in t), to
  /// 1e-9 (1 + length).
  double PrismClearance(int k, const Vec2& a, double za, const Vec2& b, double zb, double low, double high,
                        double grow) const;
  /// Obstacles whose region grown by its buffer plus `grow` the segment [a, b] may come within
  /// (their boxes do), in index order; `out` is cleared first.
  void Candidates(const Vec2& a, const Vec2& b, double grow, std::vector<int>& out) const;

  /// Whether obstacle k is convex: a circle, or a polygon without holes whose ring turns one way.
  bool Convex(int k) const;
  /// A convex polygon's ring anticlockwise (miqp's faces); empty for circles and other polygons.
  const Ring& ConvexRing(int k) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ecaso::internal
