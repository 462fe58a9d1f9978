// The metres-to-pixels layout documented in ecaso/render/mission_layout.h.
#include "ecaso/render/mission_layout.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecaso::render {
namespace {

struct BoundsAccumulator {
  Vec2 min = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 max = Vec2::Constant(-std::numeric_limits<double>::infinity());
  bool empty = true;

  void Add(const Vec2& point) {
    // A non-finite point would make the whole picture degenerate; it cannot be drawn anyway.
    if (!point.allFinite()) return;
    min = min.cwiseMin(point);
    max = max.cwiseMax(point);
    empty = false;
  }
};

}  // namespace

std::optional<WorldBox> ObstacleBox(const Obstacle& obstacle) {
  const double grow = std::isfinite(obstacle.buffer) ? std::max(obstacle.buffer, 0.0) : 0.0;
  BoundsAccumulator bounds;
  if (obstacle.shape == ObstacleShape::kCircle) {
    if (!std::isfinite(obstacle.radius)) return std::nullopt;
    bounds.Add(obstacle.center - Vec2::Constant(obstacle.radius));
    bounds.Add(obstacle.center + Vec2::Constant(obstacle.radius));
  } else {
    for (const Vec2& vertex : obstacle.outer) bounds.Add(vertex);
  }
  if (bounds.empty) return std::nullopt;
  return WorldBox{bounds.min - Vec2::Constant(grow), bounds.max + Vec2::Constant(grow)};
}

WorldBox ComputeWorldBox(const Scenario& scenario, const MissionResult& result) {
  if (scenario.area && scenario.area->min.allFinite() && scenario.area->max.allFinite() &&
      (scenario.area->max - scenario.area->min).minCoeff() > 0.0) {
    return {scenario.area->min, scenario.area->max};
  }
  BoundsAccumulator bounds;
  for (const UavSpec& uav : scenario.uavs) {
    bounds.Add(uav.start);
    bounds.Add(uav.target);
    for (const Waypoint& waypoint : uav.waypoints) bounds.Add(waypoint.position);
  }
  for (const Trajectory& trajectory : result.trajectories) {
    for (const Vec2& point : trajectory.true_pos) bounds.Add(point);
  }
  if (bounds.empty) return {Vec2(-1.0, -1.0), Vec2(1.0, 1.0)};
  if (!scenario.obstacles.empty()) {
    const double reach = std::max(kObstacleReach * (bounds.max - bounds.min).maxCoeff(), 1.0);
    const Vec2 near_min = bounds.min - Vec2::Constant(reach);
    const Vec2 near_max = bounds.max + Vec2::Constant(reach);
    BoundsAccumulator widened = bounds;
    for (const Obstacle& obstacle : scenario.obstacles) {
      const std::optional<WorldBox> box = ObstacleBox(obstacle);
      if (!box) continue;
      const Vec2 low = box->min.cwiseMax(near_min);
      const Vec2 high = box->max.cwiseMin(near_max);
      if ((high - low).minCoeff() < 0.0) continue;
      widened.Add(low);
      widened.Add(high);
    }
    bounds = widened;
  }
  const double larger_side = (bounds.max - bounds.min).maxCoeff();
  const double padding = std::max(kBoundsPadding * larger_side, 1.0);
  return {bounds.min - Vec2::Constant(padding), bounds.max + Vec2::Constant(padding)};
}

MissionLayout ComputeMissionLayout(const WorldBox& world, int width, int height) {
  return ComputeMissionLayout(world, width, height, std::nullopt);
}

std::optional<ProfileExtent> ComputeProfileExtent(const Scenario& scenario, const MissionResult& result) {
  if (scenario.dimensions != 3) return std::nullopt;
  ProfileExtent extent;
  double lowest = std::numeric_limits<double>::infinity();
  double highest = -lowest;
  for (const Trajectory& trajectory : result.trajectories) {
    const std::size_t n = std::min(trajectory.true_pos.size(), trajectory.true_z.size());
    double length = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(trajectory.true_z[i])) continue;
      lowest = std::min(lowest, trajectory.true_z[i]);
      highest = std::max(highest, trajectory.true_z[i]);
      if (i == 0 || !trajectory.true_pos[i].allFinite() || !trajectory.true_pos[i - 1].allFinite() ||
          !std::isfinite(trajectory.true_z[i - 1])) {
        continue;
      }
      length += std::hypot((trajectory.true_pos[i] - trajectory.true_pos[i - 1]).norm(),
                           trajectory.true_z[i] - trajectory.true_z[i - 1]);
    }
    extent.longest_path = std::max(extent.longest_path, length);
  }
  const bool flown = lowest <= highest;
  if (scenario.altitude && std::isfinite(scenario.altitude->min) && std::isfinite(scenario.altitude->max) &&
      scenario.altitude->min < scenario.altitude->max) {
    extent.band = *scenario.altitude;
  } else if (flown) {
    extent.band = {lowest, highest};
  } else {
    extent.band = {0.0, 1.0};
  }
  extent.lowest = flown ? lowest : extent.band.min;
  extent.highest = flown ? highest : extent.band.max;
  return extent;
}

MissionLayout ComputeMissionLayout(const WorldBox& world, int width, int height,
                                   const std::optional<ProfileExtent>& profile) {
  MissionLayout layout;
  layout.width = width;
  layout.height = height;
  layout.scale = std::min(width, height) / kReferenceSide;
  layout.world = world;

  const double larger_side = (world.max - world.min).maxCoeff();
  const Vec2 padding = Vec2::Constant(kViewPadding * larger_side);
  layout.view = {world.min - padding, world.max + padding};

  const double s = layout.scale;
  const double available_width = std::max(1.0, width - (kMarginLeft + kMarginRight) * s);
  const double panel_space = profile ? (kProfileGap + kProfileHeight) * s : 0.0;
  const double available_height = std::max(1.0, height - (kMarginTop + kMarginBottom) * s - panel_space);
  const Vec2 view_size = layout.view.max - layout.view.min;
  layout.pixels_per_metre = std::min(available_width / view_size.x(), available_height / view_size.y());
  layout.plot_width = view_size.x() * layout.pixels_per_metre;
  layout.plot_height = view_size.y() * layout.pixels_per_metre;
  layout.plot_left = kMarginLeft * s + (available_width - layout.plot_width) / 2.0;
  layout.plot_top = kMarginTop * s + (available_height - layout.plot_height) / 2.0;
  if (profile) {
    ProfilePanel panel;
    panel.left = kMarginLeft * s;
    panel.width = available_width;
    panel.top = layout.plot_top + layout.plot_height + kProfileGap * s;
    panel.height = kProfileHeight * s;
    const double longest = std::isfinite(profile->longest_path) && profile->longest_path > 0.0 ? profile->longest_path
                                                                                               : 1.0;
    panel.distance_min = -kProfileDistancePadding * longest;
    panel.distance_max = (1.0 + kProfileDistancePadding) * longest;
    panel.band = profile->band;
    const double low = std::min(profile->band.min, profile->lowest);
    const double high = std::max(profile->band.max, profile->highest);
    const double pad = std::max(kProfilePadding * (high - low), 1.0);
    panel.altitude_min = low - pad;
    panel.altitude_max = high + pad;
    layout.profile = panel;
  }
  return layout;
}

Vec2 ProfileToPixel(const ProfilePanel& panel, double distance, double altitude) {
  const double x = panel.left + (distance - panel.distance_min) / (panel.distance_max - panel.distance_min) * panel.width;
  const double y = panel.top + (panel.altitude_max - altitude) / (panel.altitude_max - panel.altitude_min) * panel.height;
  return {x, y};
}

Vec2 WorldToPixel(const MissionLayout& layout, const Vec2& world) {
  const double x = layout.plot_left + (world.x() - layout.view.min.x()) * layout.pixels_per_metre;
  // World y grows upwards, pixel y downwards.
  const double y = layout.plot_top + (layout.view.max.y() - world.y()) * layout.pixels_per_metre;
  return {x, y};
}

}  // namespace ecaso::render
