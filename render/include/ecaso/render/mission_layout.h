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
//
// In 3D (a ProfileExtent given) the bottom of the plot area gives up kProfileGap + kProfileHeight
// (times s) to the side panel: the top view fits what is left, and the panel spans the whole
// width between the left and right margins, its top kProfileGap s under the top view's plot. Its x axis is the distance flown along each path (3D arc length)
// from -2% to 102% of the longest path; its y axis the altitudes from the lower of the floor and
// the lowest flown altitude to the higher of the ceiling and the highest, padded on each side by
// kProfilePadding of that span (at least 1 m). 2D layouts are as above, with no panel.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <optional>

namespace ecaso::render {

struct WorldBox {
  Vec2 min = Vec2::Zero();  ///< m
  Vec2 max = Vec2::Zero();  ///< m
};

/// What the 3D side panel must show (ComputeProfileExtent).
struct ProfileExtent {
  double longest_path = 0.0;  ///< m, the longest 3D arc length flown
  AltitudeBand band;          ///< floor and ceiling, m
  double lowest = 0.0;        ///< m, the lowest finite altitude flown (the floor when none)
  double highest = 0.0;       ///< m, the highest (the ceiling when none)
};

/// The 3D side panel: distance flown along each path (x) against altitude (y).
struct ProfilePanel {
  double left = 0.0, top = 0.0, width = 0.0, height = 0.0;  ///< px
  double distance_min = 0.0, distance_max = 1.0;            ///< m, the x axis's ends
  double altitude_min = 0.0, altitude_max = 1.0;            ///< m, the y axis's bottom and top
  AltitudeBand band;                                         ///< the floor and ceiling drawn, m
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
  std::optional<ProfilePanel> profile;  ///< 3D only
};

inline constexpr double kReferenceSide = 1024.0;
inline constexpr double kMarginLeft = 64.0;
inline constexpr double kMarginRight = 136.0;
inline constexpr double kMarginTop = 60.0;
inline constexpr double kMarginBottom = 120.0;
inline constexpr double kViewPadding = 0.04;   ///< of the world box's larger side, each side
inline constexpr double kBoundsPadding = 0.05; ///< of the bounding box's larger side, each side
inline constexpr double kObstacleReach = 0.25; ///< how far out obstacles join the box, of its larger side
inline constexpr double kProfileHeight = 170.0; ///< the side panel's height at 1024 px
inline constexpr double kProfileGap = 56.0;     ///< between the top view and the panel: tick labels, title
inline constexpr double kProfilePadding = 0.08; ///< of the altitude span, above and below
inline constexpr double kProfileDistancePadding = 0.02; ///< of the longest path, each end

/// The bounding box of an obstacle grown by its buffer; nullopt when it has no finite extent.
std::optional<WorldBox> ObstacleBox(const Obstacle& obstacle);

/// scenario.area, or the padded bounding box of starts, targets, waypoints, true paths and the
/// obstacles near them.
WorldBox ComputeWorldBox(const Scenario& scenario, const MissionResult& result);

MissionLayout ComputeMissionLayout(const WorldBox& world, int width, int height);

/// The 3D side panel's extent; nullopt for a 2D scenario. The band is scenario.altitude, or
/// the flown altitudes when it is absent.
std::optional<ProfileExtent> ComputeProfileExtent(const Scenario& scenario, const MissionResult& result);

/// With a profile extent, the 3D layout (top view above, side panel below); without, the 2D one.
MissionLayout ComputeMissionLayout(const WorldBox& world, int width, int height,
                                   const std::optional<ProfileExtent>& profile);

/// Pixel coordinates of a point of the side panel: distance flown, m, and altitude, m.
Vec2 ProfileToPixel(const ProfilePanel& panel, double distance, double altitude);

/// Pixel coordinates of a world point, m -> px.
Vec2 WorldToPixel(const MissionLayout& layout, const Vec2& world);

}  // namespace ecaso::render
