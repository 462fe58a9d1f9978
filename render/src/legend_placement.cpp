#include "legend_placement.h"

#include <array>

namespace ecaso::render::internal {

LegendChoice LeastCrowdedCorner(const std::vector<std::pair<double, double>>& points, double box_width,
                                double box_height) {
  struct Corner {
    LegendPlacement placement;
    bool right, top;
  };
  constexpr std::array<Corner, 4> kCorners = {{{LegendPlacement::kTopLeft, false, true},
                                               {LegendPlacement::kTopRight, true, true},
                                               {LegendPlacement::kBottomRight, true, false},
                                               {LegendPlacement::kBottomLeft, false, false}}};
  LegendChoice best;
  best.covered = -1;
  for (const Corner& corner : kCorners) {
    int covered = 0;
    for (const auto& [x, y] : points) {
      const bool inside_x = corner.right ? x >= 1.0 - box_width : x <= box_width;
      const bool inside_y = corner.top ? y >= 1.0 - box_height : y <= box_height;
      if (inside_x && inside_y) ++covered;
    }
    if (best.covered < 0 || covered < best.covered) best = {corner.placement, covered};
  }
  return best;
}

}  // namespace ecaso::render::internal
