#include "obstacle_geometry.h"

// g++ 12 at -O3 reports a maybe-uninitialized false positive inside Boost.Geometry's rescale policy.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/algorithms/point_on_surface.hpp>
#include <boost/geometry/geometries/linestring.hpp>
#include <boost/geometry/geometries/multi_linestring.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <utility>

namespace ecaso::render {
namespace {

namespace bg = boost::geometry;
using Point = bg::model::d2::point_xy<double>;
using Polygon = bg::model::polygon<Point>;

bool AllFinite(const Obstacle& obstacle) {
  for (const Vec2& vertex : obstacle.outer) {
    if (!vertex.allFinite()) return false;
  }
  for (const Ring& hole : obstacle.holes) {
    for (const Vec2& vertex : hole) {
      if (!vertex.allFinite()) return false;
    }
  }
  return obstacle.outer.size() >= 3;
}

Polygon ToPolygon(const Obstacle& obstacle) {
  Polygon polygon;
  for (const Vec2& vertex : obstacle.outer) bg::append(polygon.outer(), Point(vertex.x(), vertex.y()));
  for (const Ring& hole : obstacle.holes) {
    polygon.inners().emplace_back();
    for (const Vec2& vertex : hole) bg::append(polygon.inners().back(), Point(vertex.x(), vertex.y()));
  }
  // Either orientation is valid input; correct() orients the rings and closes them.
  bg::correct(polygon);
  return polygon;
}

}  // namespace

std::vector<Vec2> InteriorPoints(const Obstacle& obstacle) {
  if (obstacle.shape == ObstacleShape::kCircle) {
    if (!obstacle.center.allFinite() || !(obstacle.radius > 0.0)) return {};
    return {obstacle.center};
  }
  if (!AllFinite(obstacle)) return {};
  const Polygon polygon = ToPolygon(obstacle);
  std::vector<Vec2> points;
  const auto add_if_inside = [&](const Point& point) {
    if (bg::within(point, polygon)) points.emplace_back(point.x(), point.y());
  };
  // A picture must not fail over a label: a shape Boost.Geometry rejects just gets none.
  try {
    if (!(bg::area(polygon) > 0.0)) return {};
    Point centroid;
    bg::centroid(polygon, centroid);
    add_if_inside(centroid);
    bg::model::box<Point> envelope;
    bg::envelope(polygon, envelope);
    add_if_inside(Point((envelope.min_corner().x() + envelope.max_corner().x()) / 2.0,
                        (envelope.min_corner().y() + envelope.max_corner().y()) / 2.0));
    // The middles of the longest pieces of a few horizontal lines across it: roomy places in a
    // ring or a U, whose centroid falls in the hole or the notch.
    std::vector<std::pair<double, Point>> middles;
    const double low = envelope.min_corner().y();
    const double high = envelope.max_corner().y();
    for (const double fraction : {0.5, 0.35, 0.65, 0.2, 0.8}) {
      const double y = low + fraction * (high - low);
      const bg::model::linestring<Point> line{{envelope.min_corner().x() - 1.0, y},
                                              {envelope.max_corner().x() + 1.0, y}};
      bg::model::multi_linestring<bg::model::linestring<Point>> pieces;
      bg::intersection(line, polygon, pieces);
      for (const auto& piece : pieces) {
        if (piece.size() < 2) continue;
        const Point& a = piece.front();
        const Point& b = piece.back();
        middles.emplace_back(std::abs(b.x() - a.x()), Point((a.x() + b.x()) / 2.0, y));
      }
    }
    std::stable_sort(middles.begin(), middles.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t i = 0; i < std::min<std::size_t>(middles.size(), 4); ++i) add_if_inside(middles[i].second);
    Point surface;
    bg::point_on_surface(polygon, surface);
    add_if_inside(surface);
  } catch (const bg::exception&) {
  }
  return points;
}

bool CoversBox(const Obstacle& obstacle, const Vec2& min, const Vec2& max) {
  if (obstacle.shape == ObstacleShape::kCircle) {
    for (const Vec2& corner : {min, max, Vec2(min.x(), max.y()), Vec2(max.x(), min.y())}) {
      if (!((corner - obstacle.center).norm() <= obstacle.radius)) return false;
    }
    return true;
  }
  if (!AllFinite(obstacle)) return false;
  const Polygon polygon = ToPolygon(obstacle);
  Polygon box;
  for (const Vec2& corner : {min, Vec2(min.x(), max.y()), max, Vec2(max.x(), min.y()), min}) {
    bg::append(box.outer(), Point(corner.x(), corner.y()));
  }
  bg::correct(box);
  try {
    return bg::covered_by(box, polygon);
  } catch (const bg::exception&) {
    return false;
  }
}

std::vector<Vec2> SimplifyRing(const std::vector<Vec2>& ring, double tolerance) {
  bg::model::linestring<Point> closed;
  for (const Vec2& vertex : ring) {
    if (vertex.allFinite()) closed.emplace_back(vertex.x(), vertex.y());
  }
  if (closed.size() < 4) return ring;
  closed.push_back(closed.front());
  bg::model::linestring<Point> simplified;
  bg::simplify(closed, simplified, tolerance);
  std::vector<Vec2> out;
  out.reserve(simplified.size());
  for (std::size_t i = 0; i + 1 < simplified.size(); ++i) out.emplace_back(simplified[i].x(), simplified[i].y());
  return out;
}

}  // namespace ecaso::render
