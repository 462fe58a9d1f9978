// A scenario's geodetic frame: [lon, lat] in degrees at the JSON edge, local east-north metres
// inside the engine. The tangent plane at frame.origin (GeographicLib's LocalCartesian) holds
// every position; docs/method.md ("Geodetic frame") gives its error.
#pragma once

#include "ecaso/scenario.h"

#include <memory>
#include <optional>
#include <string>

namespace GeographicLib {
class LocalCartesian;
}

namespace ecaso::json {

/// The farthest a position may lie from frame.origin, m: the plane shortens lengths by a fraction
/// (d / R)^2 / 2 at distance d, 1.2e-4 at 100 km (docs/method.md, "Geodetic frame").
inline constexpr double kMaxFrameDistance = 100000.0;

/// `frame.origin` of a scenario, degrees (WGS84).
struct GeoFrame {
  double lon = 0.0;
  double lat = 0.0;
};

/// Why a [lon, lat] pair is not a valid position; empty when it is.
std::string LonLatProblem(double lon, double lat);

/// Maps WGS84 points on the ellipsoid (height 0) to the east-north plane tangent at the origin and
/// back. The map is the orthographic projection of the ellipsoid onto that plane, so ToLonLat
/// inverts ToLocal exactly (to rounding) inside kMaxFrameDistance.
class GeoProjection {
 public:
  explicit GeoProjection(const GeoFrame& frame);
  ~GeoProjection();
  GeoProjection(const GeoProjection&) = delete;
  GeoProjection& operator=(const GeoProjection&) = delete;

  /// East, north of a [lon, lat] point, m.
  Vec2 ToLocal(double lon, double lat) const;
  /// [lon, lat] of the ellipsoid point whose projection is `local`, degrees.
  Vec2 ToLonLat(const Vec2& local) const;
  /// An east-north rectangle holding the whole [lon, lat] box from `min` to `max` (its edges
  /// curve in the plane), with 1 m to spare: the box itself is checked in degrees.
  Area BoundsOf(const Vec2& min, const Vec2& max) const;

 private:
  std::unique_ptr<GeographicLib::LocalCartesian> plane_;
};

}  // namespace ecaso::json
