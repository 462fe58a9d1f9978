#include "obstacle_geometry.h"

// g++ 12 at -O3 reports a maybe-uninitialized false positive inside Boost.Geometry's rescale policy.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/algorithms/point_on_surface.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop

#include <cmath>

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

}  // namespace ecaso::render
