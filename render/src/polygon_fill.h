// Triangles that fill a polygon with holes, by GLU's tessellator.
#pragma once

#include "ecaso/scenario.h"

#include <vector>

namespace ecaso::render {

/// Triangles (three vertices each) covering the points inside an odd number of the rings: an
/// outer ring and its holes, in either orientation, convex or not. Non-finite vertices are
/// dropped; fewer than three vertices in all gives no triangles.
std::vector<Vec2> TessellateEvenOdd(const std::vector<std::vector<Vec2>>& rings);

}  // namespace ecaso::render
