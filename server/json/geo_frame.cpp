#include "geo_frame.h"

#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <limits>
#include <sstream>

namespace ecaso::json {

std::string LonLatProblem(double lon, double lat) {
  if (!std::isfinite(lon) || lon < -180.0 || lon > 180.0 || !std::isfinite(lat) || lat < -90.0 || lat > 90.0) {
    std::ostringstream out;
    out.precision(17);
    out << "must be [lon, lat] in degrees with lon in [-180, 180] and lat in [-90, 90] (got [" << lon << ", " << lat
        << "])";
    return out.str();
  }
  return {};
}

GeoProjection::GeoProjection(const GeoFrame& frame)
    : plane_(std::make_unique<GeographicLib::LocalCartesian>(frame.lat, frame.lon, 0.0)) {}

GeoProjection::~GeoProjection() = default;

Vec2 GeoProjection::ToLocal(double lon, double lat) const {
  double x = 0.0, y = 0.0, z = 0.0;
  plane_->Forward(lat, lon, 0.0, x, y, z);
  return {x, y};
}

Vec2 GeoProjection::ToLonLat(const Vec2& local) const {
  // The ellipsoid lies below the plane by about d^2 / 2R; find the point of height 0 above or
  // below `local` along the plane's normal. Each pass shrinks the error by d / R (< 0.02).
  double z = 0.0, lat = 0.0, lon = 0.0, h = 0.0;
  for (int pass = 0; pass < 8; ++pass) {
    plane_->Reverse(local.x(), local.y(), z, lat, lon, h);
    double x = 0.0, y = 0.0, next_z = 0.0;
    plane_->Forward(lat, lon, 0.0, x, y, next_z);
    if (std::abs(next_z - z) < 1e-10) {
      z = next_z;
      break;
    }
    z = next_z;
  }
  plane_->Reverse(local.x(), local.y(), z, lat, lon, h);
  return {lon, lat};
}

Area GeoProjection::BoundsOf(const Vec2& min, const Vec2& max) const {
  constexpr int kSamples = 256;  // per edge: the sagitta between samples stays under 1 mm at 200 km
  Area bounds{Vec2::Constant(std::numeric_limits<double>::infinity()),
              Vec2::Constant(-std::numeric_limits<double>::infinity())};
  for (int i = 0; i <= kSamples; ++i) {
    const double f = static_cast<double>(i) / kSamples;
    const double lon = min.x() + f * (max.x() - min.x()), lat = min.y() + f * (max.y() - min.y());
    for (const Vec2& p : {ToLocal(lon, min.y()), ToLocal(lon, max.y()), ToLocal(min.x(), lat), ToLocal(max.x(), lat)}) {
      bounds.min = bounds.min.cwiseMin(p);
      bounds.max = bounds.max.cwiseMax(p);
    }
  }
  bounds.min -= Vec2::Constant(1.0);
  bounds.max += Vec2::Constant(1.0);
  return bounds;
}

}  // namespace ecaso::json
