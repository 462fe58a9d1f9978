// World-space questions about an obstacle's shape, for placing its name (Boost.Geometry).
#pragma once

#include "ecaso/scenario.h"

#include <vector>

namespace ecaso::render {

/// Points inside the obstacle (outside its holes), best first: its centroid when that lies
/// inside, the centre of its bounding box when that does, then a point Boost.Geometry's
/// point_on_surface finds. Empty for a degenerate shape.
std::vector<Vec2> InteriorPoints(const Obstacle& obstacle);

/// Whether the axis-aligned box from min to max lies wholly inside the obstacle, clear of its holes.
bool CoversBox(const Obstacle& obstacle, const Vec2& min, const Vec2& max);

}  // namespace ecaso::render
