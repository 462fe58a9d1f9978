// Where the mission picture puts things: a pure mapping from metres to pixels.
//
// The world box is scenario.area when set; otherwise the bounding box of every start, target,
// waypoint and true path point, widened to take in the obstacles near them: the part of each
// obstacle's buffered bounding box that lies within 25% of that box's larger side (at least
// 1 m) of it. Far-off obstacles stay out. That box is padded on each side by 5% of its larger
// side (at least 1 m). The view
// is the world box padded on each side by 4% of its larger side, so markers on the area's edge
// stay inside the frame. With s = min(width, height) / 1024, the margins are 64 s px on the left
// (tick labels), 136 s px on the right (legend), 60 s px on top (title) and 120 s px at the
// bottom (tick labels and caption). The view is scaled to fit what is left at one scale for
// both axes (true aspect ratio) and centred in it. Pixel coordinates have x to the right and
// y down from the image's top-left corner; pixel (i, j) covers [i, i+1) x [j, j+1).
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <optional>

namespace ecaso::render {

struct WorldBox {
  Vec2 min = Vec2::Zero();  ///< m
  Vec2 max = Vec2::Zero();  ///< m
};

struct MissionLayout {
  int width = 0;   ///< image, px
  int height = 0;  ///< image, px
  double scale = 1.0;  ///< s = min(width, height) / 1024: every pen width and font size scales by it
  WorldBox world;      ///< the area (or padded bounding box) that carries the grid
  WorldBox view;       ///< the world box plus 4%: what the plot rectangle shows
  double plot_left = 0.0;    ///< px
  double plot_top = 0.0;     ///< px
  double plot_width = 0.0;   ///< px
  double plot_height = 0.0;  ///< px
  double pixels_per_metre = 1.0;
};

inline constexpr double kReferenceSide = 1024.0;
inline constexpr double kMarginLeft = 64.0;
inline constexpr double kMarginRight = 136.0;
inline constexpr double kMarginTop = 60.0;
inline constexpr double kMarginBottom = 120.0;
inline constexpr double kViewPadding = 0.04;   ///< of the world box's larger side, each side
inline constexpr double kBoundsPadding = 0.05; ///< of the bounding box's larger side, each side
inline constexpr double kObstacleReach = 0.25; ///< how far out obstacles join the box, of its larger side

/// The bounding box of an obstacle grown by its buffer; nullopt when it has no finite extent.
std::optional<WorldBox> ObstacleBox(const Obstacle& obstacle);

/// scenario.area, or the padded bounding box of starts, targets, waypoints, true paths and the
/// obstacles near them.
WorldBox ComputeWorldBox(const Scenario& scenario, const MissionResult& result);

MissionLayout ComputeMissionLayout(const WorldBox& world, int width, int height);

/// Pixel coordinates of a world point, m -> px.
Vec2 WorldToPixel(const MissionLayout& layout, const Vec2& world);

}  // namespace ecaso::render
