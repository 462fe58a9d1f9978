// Where a panel's legend hides the least data. Pure geometry on the plot's normalised
// coordinates: (0, 0) is the bottom-left corner of the axes, (1, 1) the top-right.
#pragma once

#include "ecaso/render/plot.h"

#include <utility>
#include <vector>

namespace ecaso::render::internal {

struct LegendChoice {
  LegendPlacement corner = LegendPlacement::kTopLeft;
  int covered = 0;  ///< drawn points under the legend box in that corner
};

/// The corner whose box_width x box_height box (fractions of the axes) covers the fewest points,
/// ties broken in the order top-left, top-right, bottom-right, bottom-left.
LegendChoice LeastCrowdedCorner(const std::vector<std::pair<double, double>>& points, double box_width,
                                double box_height);

}  // namespace ecaso::render::internal
