// Shortest routes around the obstacles: a visibility graph over the corners of the obstacles
// grown by a clearance (Boost.Geometry), searched with Boost.Graph.
#pragma once

#include "ecaso/scenario.h"

#include <functional>
#include <memory>
#include <optional>
#include <vector>

namespace ecaso::internal {

class RouteMap {
 public:
  /// Requires obstacles that Validate() accepts; `clearance` (m, >= 0) is kept beyond each
  /// obstacle's buffer.
  RouteMap(const std::vector<Obstacle>& obstacles, double clearance);
  ~RouteMap();
  RouteMap(RouteMap&&) noexcept;
  RouteMap& operator=(RouteMap&&) noexcept;

  /// The shortest polyline from `from` to `to`, both included, whose segments keep the clearance
  /// beyond every buffer, or nullopt when none exists (a point enclosed by obstacles). An end
  /// closer than the clearance (but outside the buffer) leaves or joins the graph by its
  /// shortest way.
  std::optional<std::vector<Vec2>> Route(const Vec2& from, const Vec2& to) const;
  /// The cost (m, >= 0) of reaching corner `to` from corner `from` (-1: from the route's start).
  using CornerCost = std::function<double(int from, int to)>;
  /// The same, with corner_cost added for each corner the route passes (none when empty), and
  /// those corners' indices in `corners` (when given), in order.
  std::optional<std::vector<Vec2>> Route(const Vec2& from, const Vec2& to, const CornerCost& corner_cost,
                                         std::vector<int>* corners) const;
  /// The graph's corners: the range of the indices Route reports.
  int corner_count() const;
  Vec2 corner(int index) const;
  /// Whether the segment [a, b] keeps the clearance beyond every buffer.
  bool Clear(const Vec2& a, const Vec2& b) const;
  double clearance() const;
  /// The index of the obstacle whose grown boundary is nearest p (the one that encloses a point
  /// with no route out); -1 without obstacles.
  int NearestObstacle(const Vec2& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ecaso::internal
