// World-space questions about an obstacle's shape, for placing its name (Boost.Geometry).
#pragma once

#include "ecaso/scenario.h"

#include <vector>

namespace ecaso::render {

/// Points inside the obstacle (outside its holes), best first: its centroid when that lies
/// inside, the centre of its bounding box when that does, the middles of the longest pieces of
/// a few horizontal lines across it, then a point Boost.Geometry's point_on_surface finds.
/// Empty for a degenerate shape.
std::vector<Vec2> InteriorPoints(const Obstacle& obstacle);

/// Whether the axis-aligned box from min to max lies wholly inside the obstacle, clear of its holes.
bool CoversBox(const Obstacle& obstacle, const Vec2& min, const Vec2& max);

/// A closed ring (first vertex not repeated) with the vertices that change its shape by less than
/// `tolerance` dropped (Douglas-Peucker, Boost.Geometry's simplify); non-finite points are dropped.
/// Drawing a ring of a million vertices needs no more than its pixels show.
std::vector<Vec2> SimplifyRing(const std::vector<Vec2>& ring, double tolerance);

}  // namespace ecaso::render
