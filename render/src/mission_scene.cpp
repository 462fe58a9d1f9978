// The picture's composition. Pen widths and font sizes are given at 1024 px and scale with
// layout.scale, so every image size looks the same.
#include "mission_scene.h"

#include "ecaso/render/fleet_view.h"
#include "ecaso/render/mission_caption.h"
#include "mission_theme.h"
#include "obstacle_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace ecaso::render {
namespace {

struct Pens {
  double path_width, estimate_width, dash, dash_gap, gps_radius, start_radius, start_thickness, cross_arm,
      cross_width, body_outline, arrow_length, arrow_half_width, arrow_spacing, grid_width, frame_width,
      collision_thickness, collision_min_radius, closest_width, safety_width, obstacle_outline, waypoint_half,
      waypoint_halo, waypoint_ring, north_shaft, north_head_length, north_head_half;
  int title_px, subtitle_px, tick_px, label_px, legend_px, caption_px;
};

Pens PensFor(double s) {
  // Floors keep thin strokes solid at small sizes: an opaque core pixel needs about 1.5 px.
  const auto px = [s](double at_reference, double floor) { return std::max(at_reference * s, floor); };
  const auto font = [s](double at_reference) { return static_cast<int>(std::lround(std::max(at_reference * s, 6.0))); };
  Pens pens{};
  pens.path_width = px(2.6, 1.5);
  pens.estimate_width = px(1.4, 0.8);
  pens.dash = px(7.0, 2.0);
  pens.dash_gap = px(5.0, 1.5);
  pens.gps_radius = px(2.1, 0.8);
  pens.start_radius = px(6.5, 2.0);
  pens.start_thickness = px(2.2, 1.0);
  pens.cross_arm = px(7.0, 2.0);
  pens.cross_width = px(2.4, 1.0);
  pens.body_outline = px(1.2, 0.6);
  pens.arrow_length = px(11.0, 3.0);
  pens.arrow_half_width = px(5.0, 1.5);
  pens.arrow_spacing = px(120.0, 20.0);
  pens.grid_width = px(1.0, 0.5);
  pens.frame_width = px(1.2, 0.6);
  pens.collision_thickness = px(2.6, 1.0);
  pens.collision_min_radius = px(11.0, 3.0);
  pens.closest_width = px(1.6, 0.8);
  pens.safety_width = px(1.5, 0.8);
  pens.obstacle_outline = px(1.2, 0.6);
  pens.waypoint_half = px(5.5, 2.0);
  pens.waypoint_halo = px(1.5, 0.5);
  pens.waypoint_ring = px(1.2, 0.6);
  pens.north_shaft = px(2.4, 1.0);
  pens.north_head_length = px(14.0, 4.0);
  pens.north_head_half = px(7.0, 2.0);
  pens.title_px = font(24);
  pens.subtitle_px = font(15);
  pens.tick_px = font(13);
  pens.label_px = font(13);
  pens.legend_px = font(14);
  pens.caption_px = font(15);
  return pens;
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
double NiceStep(double raw) {
  if (!(raw > 0.0) || !std::isfinite(raw)) return 1.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double multiple : {1.0, 2.0, 5.0, 10.0}) {
    if (multiple * magnitude >= raw * (1.0 - 1e-9)) return multiple * magnitude;
  }
  return 10.0 * magnitude;
}

/// Largest 1, 2 or 5 times a power of ten not above `limit`.
double NiceLengthBelow(double limit) {
  if (!(limit > 0.0) || !std::isfinite(limit)) return 1.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(limit)));
  for (const double multiple : {5.0, 2.0, 1.0}) {
    if (multiple * magnitude <= limit * (1.0 + 1e-9)) return multiple * magnitude;
  }
  return magnitude;
}

std::string TickLabel(double value, double step) {
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return FormatFixed(value, decimals);
}

// The north arrow's extent above the plot's bottom at 1024 px (mission_png.h); the legend keeps
// clear of the top.
constexpr double kNorthArrowTop = 100.0;
constexpr double kNorthArrowBottom = 46.0;
// Obstacle rings are drawn with the vertices that move them by less than this dropped, px.
constexpr double kRingTolerancePx = 0.25;

struct PixelRect {
  double left, top, right, bottom;
  bool Overlaps(const PixelRect& other) const {
    return left < other.right && other.left < right && top < other.bottom && other.top < bottom;
  }
};

struct UavView {
  std::string id;
  Rgba colour;
  const UavSpec* spec = nullptr;
  const Trajectory* trajectory = nullptr;
  double radius = 0.5;  ///< m
};

class MissionPainter {
 public:
  MissionPainter(Canvas& canvas, const Scenario& scenario, const MissionResult& result, const RenderOptions& options,
                 const MissionLayout& layout)
      : canvas_(canvas),
        scenario_(scenario),
        result_(result),
        options_(options),
        layout_(layout),
        theme_(ThemeFor(options.background)),
        pens_(PensFor(layout.scale)) {
    CollectUavs();
  }

  void PaintFrame(const FrameState& frame) { PaintAnimationFrameImpl(frame); }

  void Paint() {
    if (UsesFleetView(scenario_, options_)) {
      PaintFleet();
      return;
    }
    canvas_.Clear(theme_.background);
    PaintArea();
    PaintObstacles();
    if (options_.show_gps) PaintGpsFixes();
    if (options_.show_estimates) PaintEstimates();
    PaintPaths();
    PaintWaypoints();
    PaintMarkers();
    if (options_.show_safety) PaintSafetyCircles();
    PaintClosestApproach();
    PaintCollisions();
    PaintObstacleLabels();
    PaintTitle();
    PaintLegend();
    if (layout_.profile) PaintProfile(false);
    PaintCaption();
  }

 private:
  Vec2 Px(const Vec2& world) const { return WorldToPixel(layout_, world); }
  /// 3D pictures colour the top view's paths by altitude; the animation's 2D layout does not.
  bool ByAltitude() const { return layout_.profile.has_value(); }
  Rgba AltitudeColourAt(double z) const {
    const AltitudeBand& band = layout_.profile->band;
    return AltitudeColour(band.max > band.min ? (z - band.min) / (band.max - band.min) : 0.0);
  }
  double PlotRight() const { return layout_.plot_left + layout_.plot_width; }
  double PlotBottom() const { return layout_.plot_top + layout_.plot_height; }
  double S() const { return layout_.scale; }

  void CollectUavs() {
    std::unordered_map<std::string, const Trajectory*> by_id;
    for (const Trajectory& trajectory : result_.trajectories) by_id.emplace(trajectory.id, &trajectory);
    std::unordered_set<std::string> listed;
    for (const UavSpec& spec : scenario_.uavs) {
      UavView view{spec.id, UavColour(uavs_.size(), options_.background), &spec, nullptr, spec.radius};
      if (const auto found = by_id.find(spec.id); found != by_id.end()) view.trajectory = found->second;
      listed.insert(spec.id);
      uavs_.push_back(view);
    }
    // Trajectories of UAVs the scenario does not list are still drawn, after the listed ones.
    for (const Trajectory& trajectory : result_.trajectories) {
      if (!listed.insert(trajectory.id).second) continue;
      uavs_.push_back({trajectory.id, UavColour(uavs_.size(), options_.background), nullptr, &trajectory, 0.5});
    }
    for (std::size_t k = 0; k < uavs_.size(); ++k) index_by_id_[uavs_[k].id] = k;
  }

  std::vector<Vec2> ToPixels(const std::vector<Vec2>& world_points) const {
    std::vector<Vec2> pixels;
    pixels.reserve(world_points.size());
    for (const Vec2& point : world_points) {
      if (point.allFinite()) pixels.push_back(Px(point));
    }
    return pixels;
  }

  void PaintArea() {
    const Vec2 world_top_left = Px({layout_.world.min.x(), layout_.world.max.y()});
    const Vec2 world_bottom_right = Px({layout_.world.max.x(), layout_.world.min.y()});
    canvas_.Rect(world_top_left.x(), world_top_left.y(), world_bottom_right.x(), world_bottom_right.y(),
                 theme_.area_fill);

    const Vec2 view_size = layout_.view.max - layout_.view.min;
    const double target_ticks = std::max(2.0, layout_.plot_width / (90.0 * S()));
    const double step = NiceStep(view_size.maxCoeff() / target_ticks);
    const double tick_length = 5.0 * S();
    const double first_x = std::ceil(layout_.view.min.x() / step) * step;
    const double first_y = std::ceil(layout_.view.min.y() / step) * step;
    std::vector<double> xs, ys;
    for (double x = first_x; x <= layout_.view.max.x() + 1e-9 * step && xs.size() < 200; x += step) xs.push_back(x);
    for (double y = first_y; y <= layout_.view.max.y() + 1e-9 * step && ys.size() < 200; y += step) ys.push_back(y);

    for (const double x : xs) {
      const double px = Px({x, 0.0}).x();
      canvas_.Segment({px, layout_.plot_top}, {px, PlotBottom()}, pens_.grid_width, theme_.grid);
    }
    for (const double y : ys) {
      const double py = Px({0.0, y}).y();
      canvas_.Segment({layout_.plot_left, py}, {PlotRight(), py}, pens_.grid_width, theme_.grid);
    }
    canvas_.RectOutline(world_top_left.x(), world_top_left.y(), world_bottom_right.x(), world_bottom_right.y(),
                        pens_.frame_width * 1.3, theme_.area_outline);
    canvas_.RectOutline(layout_.plot_left, layout_.plot_top, PlotRight(), PlotBottom(), pens_.frame_width,
                        theme_.frame);

    // The unit rides on the largest label of each axis.
    const double label_gap = 4.0 * S();
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double px = Px({xs[i], 0.0}).x();
      canvas_.Segment({px, PlotBottom()}, {px, PlotBottom() + tick_length}, pens_.frame_width, theme_.frame);
      const std::string label = TickLabel(xs[i], step) + (i + 1 == xs.size() ? " m" : "");
      const double width = canvas_.TextWidth(TickLabel(xs[i], step), pens_.tick_px);
      // Centre the number itself on the tick, so that the unit hangs to its right.
      canvas_.Text(px - width / 2.0, PlotBottom() + tick_length + label_gap + canvas_.CapHeight(pens_.tick_px), label,
                   pens_.tick_px, theme_.muted_text);
    }
    for (std::size_t i = 0; i < ys.size(); ++i) {
      const double py = Px({0.0, ys[i]}).y();
      canvas_.Segment({layout_.plot_left - tick_length, py}, {layout_.plot_left, py}, pens_.frame_width, theme_.frame);
      const std::string label = TickLabel(ys[i], step) + (i + 1 == ys.size() ? " m" : "");
      canvas_.Text(layout_.plot_left - tick_length - label_gap, py + canvas_.CapHeight(pens_.tick_px) / 2.0, label,
                   pens_.tick_px, theme_.muted_text, TextAlign::kRight);
    }
  }

  bool HasWaypoints() const {
    return std::any_of(scenario_.uavs.begin(), scenario_.uavs.end(),
                       [](const UavSpec& uav) { return !uav.waypoints.empty(); });
  }

  /// Fills the wedge a stroke of this half-width leaves open on the outer side of a turn from
  /// `incoming` to `outgoing` at `corner`: a round join that costs only the turn's angle.
  void RoundJoin(const Vec2& corner, const Vec2& incoming, const Vec2& outgoing, double half_width, Rgba colour) {
    const double turn = std::remainder(std::atan2(outgoing.y(), outgoing.x()) - std::atan2(incoming.y(), incoming.x()),
                                       2.0 * std::numbers::pi);
    if (!(std::abs(turn) > 0.0)) return;
    const Vec2 unit = incoming.normalized();
    // The outer side is the one the path turns away from.
    const Vec2 start = turn > 0.0 ? Vec2(unit.y(), -unit.x()) : Vec2(-unit.y(), unit.x());
    const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(turn) * half_width / 2.5)));
    Vec2 previous = corner + start * half_width;
    for (int k = 1; k <= pieces; ++k) {
      const double angle = turn * k / pieces;
      const Vec2 rotated(start.x() * std::cos(angle) - start.y() * std::sin(angle),
                         start.x() * std::sin(angle) + start.y() * std::cos(angle));
      const Vec2 next = corner + rotated * half_width;
      canvas_.Triangle(corner, previous, next, colour);
      previous = next;
    }
  }

  /// A closed ring stroked along every edge, the closing one included, with round joins.
  void ClosedStroke(const std::vector<Vec2>& ring, double width, Rgba colour) {
    const std::size_t n = ring.size();
    if (n < 2) return;
    for (std::size_t i = 0; i < n; ++i) canvas_.Segment(ring[i], ring[(i + 1) % n], width, colour);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 incoming = ring[i] - ring[(i + n - 1) % n];
      const Vec2 outgoing = ring[(i + 1) % n] - ring[i];
      if (incoming.squaredNorm() > 0.0 && outgoing.squaredNorm() > 0.0) {
        RoundJoin(ring[i], incoming, outgoing, width / 2.0, colour);
      }
    }
  }

  /// Three passes over the obstacles in view, so that no buffer band covers another obstacle:
  /// the bands (each edge stroked 2 buffers wide with round joins is the polygon grown by its
  /// buffer, less the polygon), then the fills, then the outlines. Cut to the plot rectangle.
  void PaintObstacles() {
    if (scenario_.obstacles.empty()) return;
    const double ppm = layout_.pixels_per_metre;
    for (std::size_t k = 0; k < scenario_.obstacles.size(); ++k) {
      const std::optional<WorldBox> box = ObstacleBox(scenario_.obstacles[k]);
      if (!box || (box->max - layout_.view.min).minCoeff() < 0.0 || (layout_.view.max - box->min).minCoeff() < 0.0) {
        continue;
      }
      const Obstacle& obstacle = scenario_.obstacles[k];
      std::vector<std::vector<Vec2>> rings;
      if (obstacle.shape == ObstacleShape::kPolygon) {
        rings.push_back(SimplifyRing(ToPixels(obstacle.outer), kRingTolerancePx));
        for (const Ring& hole : obstacle.holes) rings.push_back(SimplifyRing(ToPixels(hole), kRingTolerancePx));
      }
      visible_obstacles_.push_back({k, std::move(rings)});
    }
    canvas_.SetClip(std::array<double, 4>{layout_.plot_left, layout_.plot_top, PlotRight(), PlotBottom()});
    for (const VisibleObstacle& visible : visible_obstacles_) {
      const Obstacle& obstacle = scenario_.obstacles[visible.index];
      const double band = obstacle.buffer * ppm;
      if (!(band >= 0.5) || !std::isfinite(band)) continue;
      if (obstacle.shape == ObstacleShape::kCircle) {
        canvas_.Disc(Px(obstacle.center), (obstacle.radius + obstacle.buffer) * ppm, theme_.obstacle_buffer);
        continue;
      }
      for (const std::vector<Vec2>& ring : visible.rings) ClosedStroke(ring, 2.0 * band, theme_.obstacle_buffer);
    }
    for (const VisibleObstacle& visible : visible_obstacles_) {
      const Obstacle& obstacle = scenario_.obstacles[visible.index];
      if (obstacle.shape == ObstacleShape::kCircle) {
        canvas_.Disc(Px(obstacle.center), obstacle.radius * ppm, theme_.obstacle_fill);
      } else {
        canvas_.FillPolygon(visible.rings, theme_.obstacle_fill);
      }
    }
    for (const VisibleObstacle& visible : visible_obstacles_) {
      const Obstacle& obstacle = scenario_.obstacles[visible.index];
      if (obstacle.shape == ObstacleShape::kCircle) {
        canvas_.Ring(Px(obstacle.center), obstacle.radius * ppm, pens_.obstacle_outline, theme_.obstacle_outline);
      } else {
        for (const std::vector<Vec2>& ring : visible.rings) {
          ClosedStroke(ring, pens_.obstacle_outline, theme_.obstacle_outline);
        }
      }
    }
    canvas_.SetClip(std::nullopt);
  }

  Vec2 PixelToWorld(const Vec2& pixel) const {
    return {layout_.view.min.x() + (pixel.x() - layout_.plot_left) / layout_.pixels_per_metre,
            layout_.view.max.y() - (pixel.y() - layout_.plot_top) / layout_.pixels_per_metre};
  }

  bool InsidePlot(const PixelRect& box) const {
    return box.left >= layout_.plot_left && box.top >= layout_.plot_top && box.right <= PlotRight() &&
           box.bottom <= PlotBottom();
  }

  bool IsFree(const PixelRect& box) const {
    return InsidePlot(box) && std::none_of(placed_labels_.begin(), placed_labels_.end(),
                                           [&](const PixelRect& other) { return other.Overlaps(box); });
  }

  /// Names inside their obstacles where they fit; then, for a few obstacles only, beside the
  /// others on a label box. Collision and closest-approach labels were placed first and win.
  void PaintObstacleLabels() {
    constexpr std::size_t kMaxBesideLabels = 24;
    if (visible_obstacles_.empty()) return;
    const double cap = canvas_.CapHeight(pens_.label_px);
    const double pad = 3.0 * S();
    const double box_height = cap + 2.0 * pad + 0.3 * cap;
    std::vector<std::size_t> unplaced;
    for (std::size_t v = 0; v < visible_obstacles_.size(); ++v) {
      const Obstacle& obstacle = scenario_.obstacles[visible_obstacles_[v].index];
      if (obstacle.name.empty()) continue;
      const double box_width = canvas_.TextWidth(obstacle.name, pens_.label_px) + 2.0 * pad;
      bool placed = false;
      for (const Vec2& point : InteriorPoints(obstacle)) {
        const Vec2 centre = Px(point);
        const PixelRect box{centre.x() - box_width / 2.0, centre.y() - box_height / 2.0, centre.x() + box_width / 2.0,
                            centre.y() + box_height / 2.0};
        if (!IsFree(box)) continue;
        const Vec2 world_min = PixelToWorld({box.left, box.bottom});
        const Vec2 world_max = PixelToWorld({box.right, box.top});
        if (!CoversBox(obstacle, world_min, world_max)) continue;
        placed_labels_.push_back(box);
        canvas_.Text(box.left + pad, box.top + pad + cap, obstacle.name, pens_.label_px, theme_.obstacle_text);
        placed = true;
        break;
      }
      if (!placed) unplaced.push_back(v);
    }
    if (scenario_.obstacles.size() > kMaxBesideLabels) return;
    for (const std::size_t v : unplaced) {
      const Obstacle& obstacle = scenario_.obstacles[visible_obstacles_[v].index];
      const std::optional<WorldBox> world = ObstacleBox(obstacle);
      if (!world) continue;
      const Vec2 top_left = Px({world->min.x(), world->max.y()});
      const Vec2 bottom_right = Px({world->max.x(), world->min.y()});
      const double middle_x = (top_left.x() + bottom_right.x()) / 2.0;
      const double middle_y = (top_left.y() + bottom_right.y()) / 2.0;
      const double box_width = canvas_.TextWidth(obstacle.name, pens_.label_px) + 2.0 * pad;
      const double gap = 3.0 * S();
      const std::array<Vec2, 4> corners = {{{middle_x - box_width / 2.0, top_left.y() - gap - box_height},
                                            {middle_x - box_width / 2.0, bottom_right.y() + gap},
                                            {bottom_right.x() + gap, middle_y - box_height / 2.0},
                                            {top_left.x() - gap - box_width, middle_y - box_height / 2.0}}};
      for (const Vec2& corner : corners) {
        const PixelRect box{corner.x(), corner.y(), corner.x() + box_width, corner.y() + box_height};
        if (!IsFree(box)) continue;
        placed_labels_.push_back(box);
        canvas_.Rect(box.left, box.top, box.right, box.bottom, theme_.label_box);
        canvas_.Text(box.left + pad, box.top + pad + cap, obstacle.name, pens_.label_px, theme_.obstacle_text);
        break;
      }
    }
  }

  void Diamond(const Vec2& centre, double half, Rgba colour) {
    canvas_.Triangle(centre + Vec2(0, -half), centre + Vec2(half, 0), centre + Vec2(0, half), colour);
    canvas_.Triangle(centre + Vec2(0, -half), centre + Vec2(0, half), centre + Vec2(-half, 0), colour);
  }

  void PaintWaypoints() {
    for (const UavView& uav : uavs_) {
      if (uav.spec == nullptr) continue;
      for (const Waypoint& waypoint : uav.spec->waypoints) {
        if (!waypoint.position.allFinite()) continue;
        const Vec2 centre = Px(waypoint.position);
        const double tolerance = waypoint.tolerance * layout_.pixels_per_metre;
        if (tolerance > pens_.waypoint_half + pens_.waypoint_halo && std::isfinite(tolerance)) {
          canvas_.Ring(centre, tolerance, pens_.waypoint_ring, WithAlpha(uav.colour, 0.6));
        }
        // A halo in the background colour keeps the diamond apart from its own path.
        Diamond(centre, pens_.waypoint_half + pens_.waypoint_halo, theme_.background);
        Diamond(centre, pens_.waypoint_half, uav.colour);
      }
    }
  }

  void PaintGpsFixes() {
    for (const UavView& uav : uavs_) {
      if (uav.trajectory == nullptr) continue;
      const Rgba faint = WithAlpha(uav.colour, 0.38);
      for (const Vec2& fix : uav.trajectory->gps) {
        if (fix.allFinite()) canvas_.Disc(Px(fix), pens_.gps_radius, faint);
      }
    }
  }

  void PaintEstimates() {
    for (const UavView& uav : uavs_) {
      if (uav.trajectory == nullptr) continue;
      canvas_.DashedPolyline(ToPixels(uav.trajectory->estimate), pens_.estimate_width, pens_.dash, pens_.dash_gap,
                             WithAlpha(uav.colour, 0.9));
    }
  }

  void PaintPaths() {
    for (const UavView& uav : uavs_) {
      if (uav.trajectory == nullptr) continue;
      if (ByAltitude()) {
        PaintAltitudePath(*uav.trajectory);
        continue;
      }
      const std::vector<Vec2> path = ToPixels(uav.trajectory->true_pos);
      canvas_.Polyline(path, pens_.path_width, uav.colour);
      PaintArrows(path, [&](std::size_t) { return uav.colour; });
    }
  }

  /// The finite points of a 3D path, px, with their altitudes.
  void AltitudePixels(const Trajectory& trajectory, std::vector<Vec2>& pixels, std::vector<double>& zs) const {
    const std::size_t n = std::min(trajectory.true_pos.size(), trajectory.true_z.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!trajectory.true_pos[i].allFinite() || !std::isfinite(trajectory.true_z[i])) continue;
      pixels.push_back(Px(trajectory.true_pos[i]));
      zs.push_back(trajectory.true_z[i]);
    }
  }

  /// Each segment in the colour of its mean altitude, a round join in that colour at its start.
  void PaintAltitudePath(const Trajectory& trajectory) {
    std::vector<Vec2> path;
    std::vector<double> zs;
    AltitudePixels(trajectory, path, zs);
    const auto colour_of = [&](std::size_t i) { return AltitudeColourAt((zs[i] + zs[i + 1]) / 2.0); };
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const Rgba colour = colour_of(i);
      canvas_.Disc(path[i], pens_.path_width / 2.0, colour);
      canvas_.Segment(path[i], path[i + 1], pens_.path_width, colour);
    }
    PaintArrows(path, colour_of);
  }

  /// Arrowheads at regular arc length along the path, the first half a spacing in, each in the
  /// colour of the segment it sits on.
  template <typename ColourOf>
  void PaintArrows(const std::vector<Vec2>& path, const ColourOf& colour_of) {
    double next_arrow = pens_.arrow_spacing / 2.0;
    double travelled = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) {
      const Vec2 along = path[i] - path[i - 1];
      const double length = along.norm();
      if (!(length > 0.0)) continue;
      while (next_arrow + pens_.arrow_length / 2.0 <= travelled + length) {
        const double into = next_arrow - travelled + pens_.arrow_length / 2.0;
        if (into >= 0.0) canvas_.Arrowhead(path[i - 1] + along * (into / length), along, pens_.arrow_length,
                                           pens_.arrow_half_width, colour_of(i - 1));
        next_arrow += pens_.arrow_spacing;
      }
      travelled += length;
    }
  }

  void PaintBody(const Vec2& world, const UavView& uav) {
    const double radius = uav.radius * layout_.pixels_per_metre;
    canvas_.Disc(Px(world), radius, WithAlpha(uav.colour, 0.25));
    canvas_.Ring(Px(world), radius, pens_.body_outline, uav.colour);
  }

  void PaintMarkers() {
    for (const UavView& uav : uavs_) {
      std::optional<Vec2> start;
      std::optional<Vec2> end;
      if (uav.trajectory != nullptr && !uav.trajectory->true_pos.empty()) {
        if (uav.trajectory->true_pos.front().allFinite()) start = uav.trajectory->true_pos.front();
        if (uav.trajectory->true_pos.back().allFinite()) end = uav.trajectory->true_pos.back();
      }
      if (uav.spec != nullptr) start = uav.spec->start;
      if (start) PaintBody(*start, uav);
      if (end) PaintBody(*end, uav);
      if (uav.spec != nullptr) canvas_.Cross(Px(uav.spec->target), pens_.cross_arm, pens_.cross_width, uav.colour);
      if (start) canvas_.Ring(Px(*start), pens_.start_radius, pens_.start_thickness, uav.colour);
    }
  }

  double RadiusOf(const std::string& id) const {
    const auto found = index_by_id_.find(id);
    return found == index_by_id_.end() ? 0.5 : uavs_[found->second].radius;
  }

  /// Puts a label beside an anchor, trying the four diagonal corners in turn so labels do not
  /// cover each other; returns false when every place is taken.
  bool PlaceLabel(const Vec2& anchor, double clearance, const std::string& text, Rgba colour) {
    const double width = canvas_.TextWidth(text, pens_.label_px);
    const double cap = canvas_.CapHeight(pens_.label_px);
    const double pad = 3.0 * S();
    const double box_width = width + 2.0 * pad;
    const double box_height = cap + 2.0 * pad + 0.3 * cap;
    const double d = clearance * 0.75;
    const Vec2 corners[] = {{anchor.x() + d, anchor.y() - d - box_height},
                            {anchor.x() - d - box_width, anchor.y() - d - box_height},
                            {anchor.x() + d, anchor.y() + d},
                            {anchor.x() - d - box_width, anchor.y() + d}};
    for (const Vec2& corner : corners) {
      const PixelRect box{corner.x(), corner.y(), corner.x() + box_width, corner.y() + box_height};
      if (box.left < 0 || box.top < 0 || box.right > layout_.width || box.bottom > layout_.height) continue;
      if (std::any_of(placed_labels_.begin(), placed_labels_.end(),
                      [&](const PixelRect& other) { return other.Overlaps(box); })) {
        continue;
      }
      placed_labels_.push_back(box);
      canvas_.Rect(box.left, box.top, box.right, box.bottom, theme_.label_box);
      canvas_.Text(box.left + pad, box.top + pad + cap, text, pens_.label_px, colour);
      return true;
    }
    return false;
  }

  std::optional<double> LambdaAtClosestApproach(const ClosestApproach& closest) const {
    if (result_.metrics.safety_distance) return result_.metrics.safety_distance;
    // Diagnostics give distances at t + tau; take the pair's entry nearest the approach.
    std::optional<double> lambda;
    double best_gap = 0.0;
    for (const PairDiagnostic& diagnostic : result_.diagnostics) {
      const bool same_pair = (diagnostic.a == closest.a && diagnostic.b == closest.b) ||
                             (diagnostic.a == closest.b && diagnostic.b == closest.a);
      if (!same_pair) continue;
      const double gap = std::abs(diagnostic.t + scenario_.tau - closest.t);
      if (!lambda || gap < best_gap) {
        lambda = diagnostic.lambda;
        best_gap = gap;
      }
    }
    return lambda;
  }

  void PaintSafetyCircles() {
    if (!result_.closest_approach) return;
    const ClosestApproach& closest = *result_.closest_approach;
    const std::optional<double> lambda = LambdaAtClosestApproach(closest);
    if (!lambda || !(*lambda > 0.0) || !std::isfinite(*lambda)) return;
    const double radius = *lambda * layout_.pixels_per_metre;
    for (const Vec2& centre : {closest.position_a, closest.position_b}) {
      canvas_.DashedRing(Px(centre), radius, pens_.safety_width, 6.0 * S(), 4.0 * S(), theme_.safety);
    }
    safety_label_ = "λ = " + FormatFixed(*lambda, 2) + " m";
    safety_anchor_ = Px(closest.position_a) + Vec2(0.0, -radius);
  }

  void PaintClosestApproach() {
    if (!result_.closest_approach) return;
    const ClosestApproach& closest = *result_.closest_approach;
    if (!closest.position_a.allFinite() || !closest.position_b.allFinite()) return;
    const Vec2 a = Px(closest.position_a);
    const Vec2 b = Px(closest.position_b);
    canvas_.Segment(a, b, pens_.closest_width, theme_.closest);
    canvas_.Disc(a, pens_.closest_width * 1.6, theme_.closest);
    canvas_.Disc(b, pens_.closest_width * 1.6, theme_.closest);
    closest_label_ = "closest " + FormatFixed(closest.distance, 2) + " m  " + closest.a + "–" + closest.b +
                     "  t = " + FormatFixed(closest.t, 1) + " s";
    closest_anchor_ = (a + b) / 2.0;
  }

  void PaintCollisions() {
    constexpr std::size_t kMaxCollisionLabels = 16;
    std::vector<std::pair<Vec2, double>> rings;
    for (const CollisionEvent& collision : result_.collision_events) {
      if (!collision.position.allFinite()) continue;
      const double reach = collision.distance / 2.0 + std::max(RadiusOf(collision.a), RadiusOf(collision.b));
      const double radius =
          std::max(pens_.collision_min_radius, reach * layout_.pixels_per_metre + 4.0 * S());
      const Vec2 centre = Px(collision.position);
      // A thin halo in the background colour keeps the red ring readable over paths.
      canvas_.Ring(centre, radius, pens_.collision_thickness + 2.0 * S(), WithAlpha(theme_.background, 0.8));
      canvas_.Ring(centre, radius, pens_.collision_thickness, theme_.collision);
      rings.emplace_back(centre, radius);
    }
    // Labels last, above every stroke; collisions first because they matter most.
    std::size_t labelled = 0;
    for (std::size_t i = 0; i < rings.size() && labelled < kMaxCollisionLabels; ++i) {
      const CollisionEvent& collision = result_.collision_events[i];
      const std::string text = collision.a + "–" + collision.b + "  t = " + FormatFixed(collision.t, 1) + " s";
      if (PlaceLabel(rings[i].first, rings[i].second, text, theme_.collision)) ++labelled;
    }
    if (labelled < rings.size() && !rings.empty()) {
      // Crowded collisions (a head-on pile-up) still say how many there were.
      const std::string more = std::string("+") + std::to_string(rings.size() - labelled) + " more collisions";
      PlaceLabel(rings.front().first, rings.front().second * 3.0, more, theme_.collision);
    }
    if (!closest_label_.empty()) PlaceLabel(closest_anchor_, 6.0 * S(), closest_label_, theme_.closest);
    if (!safety_label_.empty()) PlaceLabel(safety_anchor_, 4.0 * S(), safety_label_, theme_.safety);
  }

  void PaintTitle() {
    const std::string& name = !scenario_.name.empty() ? scenario_.name : result_.name;
    const double baseline = 38.0 * S();
    const double width =
        canvas_.Text(layout_.plot_left, baseline, name, pens_.title_px, theme_.text, TextAlign::kLeft, FontWeight::kBold);
    const std::string subtitle = std::to_string(uavs_.size()) + (uavs_.size() == 1 ? " UAV" : " UAVs") +
                                 "  ·  τ = " + FormatShort(scenario_.tau) + " s  ·  seed " +
                                 std::to_string(scenario_.seed) + (scenario_.dimensions == 3 ? "  ·  3D" : "");
    canvas_.Text(layout_.plot_left + width + 14.0 * S(), baseline, subtitle, pens_.subtitle_px, theme_.muted_text);
  }

  std::string FitText(const std::string& text, int pixel_size, double max_width) {
    if (canvas_.TextWidth(text, pixel_size) <= max_width) return text;
    std::u32string codepoints = DecodeUtf8(text);
    // Grow the prefix until it no longer fits with the ellipsis; ids are short, so this is cheap.
    std::string prefix;
    for (const char32_t codepoint : codepoints) {
      std::string candidate = prefix;
      AppendUtf8(candidate, codepoint);
      if (canvas_.TextWidth(candidate + "…", pixel_size) > max_width) break;
      prefix = std::move(candidate);
    }
    return prefix + "…";
  }

  static void AppendUtf8(std::string& out, char32_t codepoint) {
    if (codepoint < 0x80) {
      out.push_back(static_cast<char>(codepoint));
    } else if (codepoint < 0x800) {
      out.push_back(static_cast<char>(0xC0 | (codepoint >> 6)));
      out.push_back(static_cast<char>(0x80 | (codepoint & 0x3F)));
    } else if (codepoint < 0x10000) {
      out.push_back(static_cast<char>(0xE0 | (codepoint >> 12)));
      out.push_back(static_cast<char>(0x80 | ((codepoint >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (codepoint & 0x3F)));
    } else {
      out.push_back(static_cast<char>(0xF0 | (codepoint >> 18)));
      out.push_back(static_cast<char>(0x80 | ((codepoint >> 12) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | ((codepoint >> 6) & 0x3F)));
      out.push_back(static_cast<char>(0x80 | (codepoint & 0x3F)));
    }
  }

  void PaintLegend() {
    const double left = PlotRight() + 20.0 * S();
    const double right = layout_.width - 10.0 * S();
    if (right - left < 10.0 * S()) return;
    const double row = 22.0 * S();
    const double swatch = 24.0 * S();
    const double text_left = left + swatch + 8.0 * S();
    const double cap = canvas_.CapHeight(pens_.legend_px);
    double y = layout_.plot_top + cap;

    canvas_.Text(left, y, "UAVs", pens_.legend_px, theme_.text, TextAlign::kLeft, FontWeight::kBold);
    y += row;

    // Below the UAVs: a key of the symbols, then the scale bar at the plot's bottom.
    const bool has_obstacles = !scenario_.obstacles.empty();
    const bool has_waypoints = HasWaypoints();
    const int key_rows = 4 + (options_.show_estimates ? 1 : 0) + (options_.show_gps ? 1 : 0) +
                         (options_.show_safety ? 1 : 0) + 1 + (has_waypoints ? 1 : 0) + (has_obstacles ? 1 : 0);
    const double scale_bar_height = (options_.geodetic ? kNorthArrowTop : 40.0) * S();
    const double uav_space = PlotBottom() - scale_bar_height - (key_rows + 1) * row - y;
    const auto fitting_rows = static_cast<std::size_t>(std::max(0.0, std::floor(uav_space / row)));
    const std::size_t shown =
        uavs_.size() <= fitting_rows ? uavs_.size() : (fitting_rows > 0 ? fitting_rows - 1 : 0);
    for (std::size_t k = 0; k < shown; ++k) {
      const double mid = y - cap / 2.0;
      canvas_.Segment({left, mid}, {left + swatch, mid}, pens_.path_width, uavs_[k].colour);
      canvas_.Ring({left + swatch / 2.0, mid}, pens_.start_radius * 0.8, pens_.start_thickness, uavs_[k].colour);
      canvas_.Text(text_left, y, FitText(uavs_[k].id, pens_.legend_px, right - text_left), pens_.legend_px,
                   theme_.text);
      y += row;
    }
    if (shown < uavs_.size()) {
      canvas_.Text(text_left, y, std::string("+") + std::to_string(uavs_.size() - shown) + " more", pens_.legend_px,
                   theme_.muted_text);
      y += row;
    }

    y += row * 0.6;
    canvas_.Text(left, y, "Key", pens_.legend_px, theme_.text, TextAlign::kLeft, FontWeight::kBold);
    y += row;
    const Rgba key = theme_.muted_text;
    const auto key_row = [&](const std::string& label, auto&& draw_symbol) {
      draw_symbol(Vec2(left + swatch / 2.0, y - cap / 2.0));
      canvas_.Text(text_left, y, label, pens_.legend_px, theme_.muted_text);
      y += row;
    };
    key_row("start", [&](const Vec2& c) { canvas_.Ring(c, pens_.start_radius * 0.8, pens_.start_thickness, key); });
    key_row("target", [&](const Vec2& c) { canvas_.Cross(c, pens_.cross_arm * 0.8, pens_.cross_width, key); });
    if (has_waypoints) {
      key_row("waypoint", [&](const Vec2& c) {
        canvas_.Ring(c, pens_.waypoint_half * 1.7, pens_.waypoint_ring, WithAlpha(key, 0.6));
        Diamond(c, pens_.waypoint_half, key);
      });
    }
    key_row(ByAltitude() ? "path (altitude)" : "true path", [&](const Vec2& c) {
      if (ByAltitude()) {
        AltitudeSwatch(c, swatch, pens_.path_width);
        return;
      }
      canvas_.Segment(c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0), pens_.path_width, key);
      canvas_.Arrowhead(c + Vec2(swatch / 2.0, 0), Vec2(1, 0), pens_.arrow_length * 0.8, pens_.arrow_half_width * 0.8,
                        key);
    });
    if (options_.show_estimates) {
      key_row("estimate", [&](const Vec2& c) {
        canvas_.DashedPolyline({c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0)}, pens_.estimate_width * 1.3,
                               pens_.dash, pens_.dash_gap, key);
      });
    }
    if (options_.show_gps) {
      key_row("GPS fix", [&](const Vec2& c) {
        for (const double dx : {-0.35, 0.0, 0.35}) canvas_.Disc(c + Vec2(dx * swatch, 0), pens_.gps_radius, key);
      });
    }
    key_row("collision", [&](const Vec2& c) {
      canvas_.Ring(c, pens_.collision_min_radius * 0.6, pens_.collision_thickness * 0.8, theme_.collision);
    });
    key_row("closest", [&](const Vec2& c) {
      canvas_.Segment(c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0), pens_.closest_width, theme_.closest);
    });
    if (has_obstacles) {
      key_row("obstacle", [&](const Vec2& c) {
        const double half = swatch / 2.0;
        const double inner = half * 0.55;
        canvas_.Rect(c.x() - half, c.y() - cap * 0.7, c.x() + half, c.y() + cap * 0.7, theme_.obstacle_buffer);
        canvas_.Rect(c.x() - inner, c.y() - cap * 0.4, c.x() + inner, c.y() + cap * 0.4, theme_.obstacle_fill);
        canvas_.RectOutline(c.x() - inner, c.y() - cap * 0.4, c.x() + inner, c.y() + cap * 0.4, pens_.obstacle_outline,
                            theme_.obstacle_outline);
      });
    }
    if (options_.show_safety) {
      key_row("λ circle", [&](const Vec2& c) {
        canvas_.DashedRing(c, pens_.collision_min_radius * 0.7, pens_.safety_width, 3.0 * S(), 2.0 * S(), theme_.safety);
      });
    }
    PaintScaleBar(left, right);
    if (options_.geodetic) PaintNorthArrow(left);
  }

  /// An arrow up the page with an N over it: +y is north in the east-north frame.
  void PaintNorthArrow(double left) {
    const double x = left + 10.0 * S();
    const double tip = PlotBottom() - 80.0 * S();
    const double tail = PlotBottom() - kNorthArrowBottom * S();
    canvas_.Segment({x, tail}, {x, tip + pens_.north_head_length * 0.5}, pens_.north_shaft, theme_.text);
    canvas_.Arrowhead({x, tip}, Vec2(0.0, -1.0), pens_.north_head_length, pens_.north_head_half, theme_.text);
    canvas_.Text(x, tip - 4.0 * S(), "N", pens_.legend_px, theme_.text, TextAlign::kCentre, FontWeight::kBold);
  }

  void PaintScaleBar(double left, double right) {
    const double max_pixels = std::min(100.0 * S(), right - left);
    const double metres = NiceLengthBelow(max_pixels / layout_.pixels_per_metre);
    const double pixels = metres * layout_.pixels_per_metre;
    const double bar_y = PlotBottom() - 4.0 * S();
    const double tick = 5.0 * S();
    canvas_.Segment({left, bar_y}, {left + pixels, bar_y}, pens_.frame_width * 2.0, theme_.text);
    canvas_.Segment({left, bar_y - tick}, {left, bar_y + pens_.frame_width}, pens_.frame_width * 1.5, theme_.text);
    canvas_.Segment({left + pixels, bar_y - tick}, {left + pixels, bar_y + pens_.frame_width}, pens_.frame_width * 1.5,
                    theme_.text);
    // Geodetic pictures cover kilometres; local ones keep their metres.
    const std::string length =
        options_.geodetic && metres >= 1000.0 ? FormatShort(metres / 1000.0) + " km" : FormatShort(metres) + " m";
    canvas_.Text(left + pixels / 2.0, bar_y - tick - 4.0 * S(), length, pens_.legend_px, theme_.text,
                 TextAlign::kCentre);
  }

  void PaintCaption() {
    const std::vector<CaptionItem> items = BuildCaption(scenario_, result_);
    // Under the plot, not the image: wide images centre the plot, and the caption follows it.
    const double left = std::max(24.0 * S(), layout_.plot_left - 40.0 * S());
    const double max_width = layout_.width - left - 24.0 * S();
    const double separator_width = 22.0 * S();
    const double line_height = 22.0 * S();
    // Wrap greedily into lines, then draw them upwards from the image's bottom edge.
    std::vector<std::vector<std::size_t>> lines(1);
    double used = 0.0;
    std::vector<double> widths;
    for (std::size_t i = 0; i < items.size(); ++i) {
      widths.push_back(canvas_.TextWidth(items[i].text, pens_.caption_px));
      const double needed = (lines.back().empty() ? 0.0 : separator_width) + widths[i];
      if (!lines.back().empty() && used + needed > max_width) {
        lines.emplace_back();
        used = 0.0;
      }
      used += (lines.back().empty() ? 0.0 : separator_width) + widths[i];
      lines.back().push_back(i);
    }
    double baseline = layout_.height - 16.0 * S() - static_cast<double>(lines.size() - 1) * line_height;
    for (const std::vector<std::size_t>& line : lines) {
      double x = left;
      for (std::size_t n = 0; n < line.size(); ++n) {
        const CaptionItem& item = items[line[n]];
        if (n > 0) {
          canvas_.Text(x + separator_width / 2.0, baseline, "·", pens_.caption_px, theme_.muted_text,
                       TextAlign::kCentre);
          x += separator_width;
        }
        canvas_.Text(x, baseline, item.text, pens_.caption_px, item.alert ? theme_.collision : theme_.text);
        x += widths[line[n]];
      }
      baseline += line_height;
    }
  }


  // ---- The 3D side panel (altitude_view.h) ----

  /// A short path of four altitude colours, low to high, for the legends.
  void AltitudeSwatch(const Vec2& centre, double length, double width) {
    constexpr int kPieces = 4;
    for (int k = 0; k < kPieces; ++k) {
      const Vec2 from = centre + Vec2(length * (static_cast<double>(k) / kPieces - 0.5), 0.0);
      const Vec2 to = centre + Vec2(length * (static_cast<double>(k + 1) / kPieces - 0.5), 0.0);
      canvas_.Segment(from, to, width, AltitudeColour((k + 0.5) / kPieces));
    }
  }

  /// Cumulative 3D distance flown at each point (NaN where the point is not finite).
  static std::vector<double> DistanceFlown(const Trajectory& trajectory) {
    const std::size_t n = std::min(trajectory.true_pos.size(), trajectory.true_z.size());
    std::vector<double> flown(n, std::numeric_limits<double>::quiet_NaN());
    double length = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!trajectory.true_pos[i].allFinite() || !std::isfinite(trajectory.true_z[i])) continue;
      if (i > 0 && std::isfinite(flown[i - 1])) {
        length += std::hypot((trajectory.true_pos[i] - trajectory.true_pos[i - 1]).norm(),
                             trajectory.true_z[i] - trajectory.true_z[i - 1]);
      }
      flown[i] = length;
    }
    return flown;
  }

  double TimeOf(const Trajectory& trajectory, std::size_t i) const {
    return i < trajectory.t.size() ? trajectory.t[i] : static_cast<double>(i) * scenario_.tau;
  }

  /// One UAV's altitude against distance flown: opaque in its own colour (detail) or, in the
  /// fleet view, thin segments of `colour`, or of the altitude colour when `colour` is nullopt,
  /// within the window.
  void PaintProfileLine(const Trajectory& trajectory, std::optional<Rgba> colour, double width, double alpha,
                        bool fleet) {
    const ProfilePanel& panel = *layout_.profile;
    const std::vector<double> flown = DistanceFlown(trajectory);
    if (!fleet) {
      std::vector<Vec2> points;
      for (std::size_t i = 0; i < flown.size(); ++i) {
        if (std::isfinite(flown[i])) points.push_back(ProfileToPixel(panel, flown[i], trajectory.true_z[i]));
      }
      canvas_.Polyline(points, width, *colour);
      return;
    }
    std::optional<std::pair<Vec2, double>> last;
    const double min_step = std::max(1.0, 1.5 * S());
    for (std::size_t i = 0; i < flown.size(); ++i) {
      if (!std::isfinite(flown[i]) || !InWindow(TimeOf(trajectory, i))) {
        last.reset();
        continue;
      }
      const double z = trajectory.true_z[i];
      const Vec2 pixel = ProfileToPixel(panel, flown[i], z);
      if (!last) {
        last.emplace(pixel, z);
        continue;
      }
      if ((pixel - last->first).norm() < min_step && i + 1 < flown.size()) continue;
      const Rgba drawn = colour ? *colour : AltitudeColourAt((last->second + z) / 2.0);
      canvas_.Segment(last->first, pixel, width, WithAlpha(drawn, alpha));
      last.emplace(pixel, z);
    }
  }

  void PaintProfile(bool fleet) {
    const ProfilePanel& panel = *layout_.profile;
    const double left = panel.left;
    const double right = panel.left + panel.width;
    const double top = panel.top;
    const double bottom = panel.top + panel.height;
    const auto at = [&](double distance, double z) { return ProfileToPixel(panel, distance, z); };
    const double ceiling_y = at(0.0, panel.band.max).y();
    const double floor_y = at(0.0, panel.band.min).y();
    const int small_px = std::max(6, static_cast<int>(std::lround(11.0 * S())));

    // The title over the panel's left end.
    const double title_y = top - 10.0 * S();
    const double title_width =
        canvas_.Text(left, title_y, "Side view", pens_.legend_px, theme_.text, TextAlign::kLeft, FontWeight::kBold);
    canvas_.Text(left + title_width + 10.0 * S(), title_y, "altitude against distance flown along each path",
                 pens_.label_px, theme_.muted_text);

    // The airspace between floor and ceiling, as the top view's area; grid, then the frame.
    canvas_.Rect(left, ceiling_y, right, floor_y, theme_.area_fill);
    const double x_step = NiceStep((panel.distance_max - panel.distance_min) / std::max(2.0, panel.width / (90.0 * S())));
    const double y_step =
        NiceStep((panel.altitude_max - panel.altitude_min) / std::max(2.0, panel.height / (36.0 * S())));
    std::vector<double> xs, ys;
    for (double x = std::ceil(panel.distance_min / x_step) * x_step;
         x <= panel.distance_max + 1e-9 * x_step && xs.size() < 200; x += x_step) {
      xs.push_back(x);
    }
    for (double y = std::ceil(panel.altitude_min / y_step) * y_step;
         y <= panel.altitude_max + 1e-9 * y_step && ys.size() < 200; y += y_step) {
      ys.push_back(y);
    }
    for (const double x : xs) {
      const double px = at(x, 0.0).x();
      canvas_.Segment({px, top}, {px, bottom}, pens_.grid_width, theme_.grid);
    }
    for (const double y : ys) {
      const double py = at(0.0, y).y();
      canvas_.Segment({left, py}, {right, py}, pens_.grid_width, theme_.grid);
    }
    for (const double y : {ceiling_y, floor_y}) {
      canvas_.Segment({left, y}, {right, y}, pens_.frame_width * 1.3, theme_.area_outline);
    }
    canvas_.RectOutline(left, top, right, bottom, pens_.frame_width, theme_.frame);

    const double tick_length = 5.0 * S();
    const double label_gap = 4.0 * S();
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double px = at(xs[i], 0.0).x();
      canvas_.Segment({px, bottom}, {px, bottom + tick_length}, pens_.frame_width, theme_.frame);
      const std::string number = TickLabel(xs[i], x_step);
      const double width = canvas_.TextWidth(number, pens_.tick_px);
      canvas_.Text(px - width / 2.0, bottom + tick_length + label_gap + canvas_.CapHeight(pens_.tick_px),
                   number + (i + 1 == xs.size() ? " m" : ""), pens_.tick_px, theme_.muted_text);
    }
    for (std::size_t i = 0; i < ys.size(); ++i) {
      const double py = at(0.0, ys[i]).y();
      canvas_.Segment({left - tick_length, py}, {left, py}, pens_.frame_width, theme_.frame);
      canvas_.Text(left - tick_length - label_gap, py + canvas_.CapHeight(pens_.tick_px) / 2.0,
                   TickLabel(ys[i], y_step) + (i + 1 == ys.size() ? " m" : ""), pens_.tick_px, theme_.muted_text,
                   TextAlign::kRight);
    }

    // The paths, cut to the panel.
    canvas_.SetClip(std::array<double, 4>{left, top, right, bottom});
    if (!fleet) {
      for (const UavView& uav : uavs_) {
        if (uav.trajectory != nullptr) PaintProfileLine(*uav.trajectory, uav.colour, pens_.path_width * 0.8, 1.0, false);
      }
    } else {
      const double width = std::max(1.2 * S(), 0.8);
      if (!options_.focus.empty()) {
        for (const UavView& uav : uavs_) {
          if (uav.trajectory == nullptr || InFocus(uav.id)) continue;
          PaintProfileLine(*uav.trajectory, theme_.muted_text, width, kFleetPathAlpha / 3.0, true);
        }
      }
      for (const UavView& uav : uavs_) {
        if (uav.trajectory == nullptr || !InFocus(uav.id)) continue;
        const bool focused = uav.id == options_.focus;
        PaintProfileLine(*uav.trajectory, std::nullopt, focused ? 2.0 * width : width,
                         focused ? 1.0 : kFleetPathAlpha, true);
      }
    }
    PaintProfileConflicts(fleet);
    // The band's names, over the paths, inside the right end.
    const double cap = canvas_.CapHeight(small_px);
    const double inset = 6.0 * S();
    canvas_.Text(right - inset, ceiling_y - 3.0 * S(), "ceiling", small_px, theme_.muted_text, TextAlign::kRight);
    canvas_.Text(right - inset, floor_y + cap + 3.0 * S(), "floor", small_px, theme_.muted_text, TextAlign::kRight);
    canvas_.SetClip(std::nullopt);

    PaintAltitudeBar(right + 20.0 * S(), ceiling_y, floor_y, title_y, small_px);
  }

  /// Where a UAV was on the side panel at time t, interpolated between its steps.
  std::optional<Vec2> ProfilePointAt(const std::string& id, double t) {
    const auto found = index_by_id_.find(id);
    if (found == index_by_id_.end() || uavs_[found->second].trajectory == nullptr) return std::nullopt;
    const Trajectory& trajectory = *uavs_[found->second].trajectory;
    auto [cached, inserted] = flown_by_id_.try_emplace(id);
    if (inserted) cached->second = DistanceFlown(trajectory);
    const std::vector<double>& flown = cached->second;
    if (flown.empty()) return std::nullopt;
    std::size_t i = 0;
    while (i + 1 < flown.size() && TimeOf(trajectory, i + 1) <= t) ++i;
    std::size_t j = std::min(i + 1, flown.size() - 1);
    const double span = TimeOf(trajectory, j) - TimeOf(trajectory, i);
    const double w = span > 0.0 ? std::clamp((t - TimeOf(trajectory, i)) / span, 0.0, 1.0) : 0.0;
    if (!std::isfinite(flown[i]) || !std::isfinite(flown[j])) return std::nullopt;
    return ProfileToPixel(*layout_.profile, flown[i] + (flown[j] - flown[i]) * w,
                          trajectory.true_z[i] + (trajectory.true_z[j] - trajectory.true_z[i]) * w);
  }

  /// Each collision (both fleet and detail) and, in the fleet view, each near miss, on both UAVs'
  /// lines at its time: where along their paths, and at what altitude, they met.
  void PaintProfileConflicts(bool fleet) {
    const Rgba halo = WithAlpha(theme_.background, 0.8);
    if (fleet) {
      const Rgba near_miss = FromArray(kNearMissColour);
      const double disc = std::max(2.5 * S(), 1.5);
      for (const NearMiss& miss : near_misses_.events) {
        if (!InWindow(miss.t) || !ShowsPair(miss.a, miss.b)) continue;
        for (const std::string* id : {&miss.a, &miss.b}) {
          const std::optional<Vec2> point = ProfilePointAt(*id, miss.t);
          if (!point) continue;
          canvas_.Disc(*point, disc + 1.0 * S(), halo);
          canvas_.Disc(*point, disc, near_miss);
        }
      }
    }
    const double radius = std::max(6.0 * S(), 3.0);
    for (const CollisionEvent& collision : result_.collision_events) {
      if (fleet && (!InWindow(collision.t) || !ShowsPair(collision.a, collision.b))) continue;
      for (const std::string* id : {&collision.a, &collision.b}) {
        const std::optional<Vec2> point = ProfilePointAt(*id, collision.t);
        if (!point) continue;
        canvas_.Ring(*point, radius, pens_.collision_thickness + 2.0 * S(), halo);
        canvas_.Ring(*point, radius, pens_.collision_thickness, theme_.collision);
      }
    }
  }

  /// The altitude colour bar, on the side panel's own altitude axis: floor at the bottom.
  void PaintAltitudeBar(double left, double ceiling_y, double floor_y, double title_y, int small_px) {
    if (layout_.width - 10.0 * S() - left < 10.0 * S()) return;
    const AltitudeBand& band = layout_.profile->band;
    canvas_.Text(left, title_y, "Altitude", pens_.legend_px, theme_.text, TextAlign::kLeft, FontWeight::kBold);
    const double bar_width = 14.0 * S();
    const double bar_height = floor_y - ceiling_y;
    constexpr int kBands = 64;
    for (int k = 0; k < kBands; ++k) {
      const double top = ceiling_y + bar_height * k / kBands;
      const double bottom = ceiling_y + bar_height * (k + 1) / kBands;
      canvas_.Rect(left, top, left + bar_width, bottom + 0.5, AltitudeColour(1.0 - (k + 0.5) / kBands));
    }
    canvas_.RectOutline(left, ceiling_y, left + bar_width, floor_y, pens_.frame_width, theme_.frame);
    // The floor, the ceiling, and the round altitudes between them that leave room for a label.
    const double cap = canvas_.CapHeight(small_px);
    const double span = band.max - band.min;
    std::vector<double> ticks = {band.min, band.max};
    const double step = NiceStep(span / std::max(1.0, bar_height / (3.0 * cap)));
    for (double z = std::ceil(band.min / step) * step; z < band.max && ticks.size() < 40; z += step) {
      const double from_ends = std::min(z - band.min, band.max - z) / span * bar_height;
      if (from_ends >= 2.0 * cap) ticks.push_back(z);
    }
    for (const double z : ticks) {
      const double y = floor_y - (z - band.min) / span * bar_height;
      canvas_.Segment({left + bar_width, y}, {left + bar_width + 4.0 * S(), y}, pens_.frame_width, theme_.frame);
      // Whole metres unless the band's own ends are not.
      const std::string label = FormatFixed(z, std::abs(z - std::round(z)) < 0.05 ? 0 : 1);
      canvas_.Text(left + bar_width + 7.0 * S(), y + cap / 2.0, label + " m", small_px, theme_.muted_text);
    }
  }


  // ---- The fleet view (fleet_view.h) ----

  static Rgba FromArray(const std::array<std::uint8_t, 3>& c) { return {c[0], c[1], c[2], 255}; }

  Rgba RampColour(double fraction) const {
    const bool dark = options_.background == Background::kDark;
    const Rgba low = dark ? Rgba{62, 74, 94, 255} : FromArray(kFleetRampLow);
    const Rgba high = dark ? Rgba{158, 218, 255, 255} : FromArray(kFleetRampHigh);
    const double f = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
    const auto mix = [f](std::uint8_t a, std::uint8_t b) {
      return static_cast<std::uint8_t>(std::lround(a + (static_cast<double>(b) - a) * f));
    };
    return {mix(low.r, high.r), mix(low.g, high.g), mix(low.b, high.b), 255};
  }

  Rgba IncursionColour() const {
    return options_.background == Background::kDark ? Rgba{214, 150, 235, 255} : Rgba{152, 78, 163, 255};
  }

  bool InWindow(double t) const {
    return !options_.window || (t >= (*options_.window)[0] && t <= (*options_.window)[1]);
  }

  bool InFocus(const std::string& id) const { return options_.focus.empty() || focus_group_.count(id) > 0; }

  /// The focused UAV and those that came within 3 times their required distance of it.
  void CollectFocusGroup() {
    if (options_.focus.empty()) return;
    focus_group_.insert(options_.focus);
    const auto found = index_by_id_.find(options_.focus);
    if (found == index_by_id_.end()) return;
    const UavView& focus = uavs_[found->second];
    if (focus.trajectory == nullptr || focus.spec == nullptr) return;
    for (const UavView& other : uavs_) {
      if (&other == &focus || other.trajectory == nullptr || other.spec == nullptr) continue;
      const double reach = 3.0 * RequiredDistance(scenario_, *focus.spec, *other.spec);
      const std::size_t n = std::min(focus.trajectory->true_pos.size(), other.trajectory->true_pos.size());
      const bool three_d = scenario_.dimensions == 3 && focus.trajectory->true_z.size() >= n &&
                           other.trajectory->true_z.size() >= n;
      for (std::size_t i = 0; i < n; ++i) {
        const double horizontal = (focus.trajectory->true_pos[i] - other.trajectory->true_pos[i]).norm();
        const double distance =
            three_d ? std::hypot(horizontal, focus.trajectory->true_z[i] - other.trajectory->true_z[i]) : horizontal;
        if (distance < reach) {
          focus_group_.insert(other.id);
          break;
        }
      }
    }
  }

  double ExtraDistanceOf(const std::string& id) const {
    const auto found = extra_by_id_.find(id);
    return found == extra_by_id_.end() ? 0.0 : found->second;
  }

  void PaintFleet() {
    for (const UavOutcome& outcome : result_.uavs) {
      extra_by_id_[outcome.id] = std::isfinite(outcome.extra_distance) ? std::max(0.0, outcome.extra_distance) : 0.0;
    }
    double largest = 0.0;
    for (const auto& [id, extra] : extra_by_id_) largest = std::max(largest, extra);
    ramp_top_ = largest > 0.0 ? NiceStep(largest) : 1.0;
    CollectFocusGroup();
    near_misses_ = FindNearMisses(scenario_, result_);

    canvas_.Clear(theme_.background);
    PaintArea();
    PaintObstacles();
    PaintFleetPaths();
    PaintFleetConflicts();
    PaintObstacleLabels();
    PaintTitle();
    PaintFleetLegend();
    if (layout_.profile) PaintProfile(true);
    PaintCaption();
  }

  /// With by_altitude, each segment takes the altitude colour of its ends' mean, at colour's alpha.
  void PaintFleetPath(const UavView& uav, Rgba colour, double width, bool by_altitude = false) {
    const Trajectory& trajectory = *uav.trajectory;
    const std::size_t n = trajectory.true_pos.size();
    by_altitude = by_altitude && trajectory.true_z.size() >= n;
    const double alpha = colour.a / 255.0;
    // Points closer than a pixel to the last drawn one add nothing but overlapping ends.
    std::optional<Vec2> last;
    double last_z = 0.0;
    const double min_step = std::max(1.0, 1.5 * S());
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& world = trajectory.true_pos[i];
      const double t = i < trajectory.t.size() ? trajectory.t[i] : static_cast<double>(i) * scenario_.tau;
      if (!world.allFinite() || !InWindow(t) || (by_altitude && !std::isfinite(trajectory.true_z[i]))) {
        last.reset();
        continue;
      }
      const Vec2 pixel = Px(world);
      const double z = by_altitude ? trajectory.true_z[i] : 0.0;
      if (!last) {
        last = pixel;
        last_z = z;
        continue;
      }
      if ((pixel - *last).norm() < min_step && i + 1 < n) continue;
      canvas_.Segment(*last, pixel, width,
                      by_altitude ? WithAlpha(AltitudeColourAt((last_z + z) / 2.0), alpha) : colour);
      last = pixel;
      last_z = z;
    }
  }

  void PaintFleetPaths() {
    std::vector<const UavView*> order;
    for (const UavView& uav : uavs_) {
      if (uav.trajectory != nullptr && !uav.trajectory->true_pos.empty()) order.push_back(&uav);
    }
    // The detours matter most, so they lie on top.
    std::stable_sort(order.begin(), order.end(), [&](const UavView* a, const UavView* b) {
      return ExtraDistanceOf(a->id) < ExtraDistanceOf(b->id);
    });
    const double width = std::max(1.2 * S(), 0.8);
    canvas_.SetClip(std::array<double, 4>{layout_.plot_left, layout_.plot_top, PlotRight(), PlotBottom()});
    if (!options_.focus.empty()) {
      for (const UavView* uav : order) {
        if (!InFocus(uav->id)) PaintFleetPath(*uav, WithAlpha(theme_.muted_text, kFleetPathAlpha / 3.0), width);
      }
    }
    for (const UavView* uav : order) {
      if (!InFocus(uav->id)) continue;
      const bool focused = uav->id == options_.focus;
      PaintFleetPath(*uav, WithAlpha(RampColour(ExtraDistanceOf(uav->id) / ramp_top_), focused ? 1.0 : kFleetPathAlpha),
                     focused ? 2.0 * width : width, ByAltitude());
    }
    canvas_.SetClip(std::nullopt);
  }

  bool ShowsPair(const std::string& a, const std::string& b) const {
    return options_.focus.empty() || a == options_.focus || b == options_.focus;
  }

  void PaintFleetConflicts() {
    const Rgba near_miss = FromArray(kNearMissColour);
    const Rgba halo = WithAlpha(theme_.background, 0.8);
    const double disc = std::max(3.5 * S(), 2.0);
    canvas_.SetClip(std::array<double, 4>{layout_.plot_left, layout_.plot_top, PlotRight(), PlotBottom()});
    for (const NearMiss& miss : near_misses_.events) {
      if (!InWindow(miss.t) || !ShowsPair(miss.a, miss.b)) continue;
      const Vec2 a = Px(miss.position_a);
      const Vec2 b = Px(miss.position_b);
      canvas_.Segment(a, b, pens_.closest_width, near_miss);
      canvas_.Disc((a + b) / 2.0, disc + 1.2 * S(), halo);
      canvas_.Disc((a + b) / 2.0, disc, near_miss);
      ++shown_near_misses_;
    }
    for (const CollisionEvent& collision : result_.collision_events) {
      if (!collision.position.allFinite() || !InWindow(collision.t) || !ShowsPair(collision.a, collision.b)) continue;
      const double reach = collision.distance / 2.0 + std::max(RadiusOf(collision.a), RadiusOf(collision.b));
      const double radius = std::max(7.0 * S(), reach * layout_.pixels_per_metre + 3.0 * S());
      const Vec2 centre = Px(collision.position);
      canvas_.Ring(centre, radius, pens_.collision_thickness + 2.0 * S(), halo);
      canvas_.Ring(centre, radius, pens_.collision_thickness, theme_.collision);
    }
    for (const IncursionEvent& incursion : result_.incursion_events) {
      if (!incursion.position.allFinite() || !InWindow(incursion.t)) continue;
      if (!options_.focus.empty() && incursion.uav != options_.focus) continue;
      const Vec2 centre = Px(incursion.position);
      canvas_.Cross(centre, pens_.cross_arm * 0.8, pens_.cross_width + 2.0 * S(), halo);
      canvas_.Cross(centre, pens_.cross_arm * 0.8, pens_.cross_width, IncursionColour());
    }
    canvas_.SetClip(std::nullopt);
  }

  void PaintFleetLegend() {
    const double left = PlotRight() + 20.0 * S();
    const double right = layout_.width - 10.0 * S();
    if (right - left < 10.0 * S()) return;
    const double row = 20.0 * S();
    const double swatch = 24.0 * S();
    const double text_left = left + swatch + 8.0 * S();
    const double cap = canvas_.CapHeight(pens_.legend_px);
    const int small_px = std::max(6, static_cast<int>(std::lround(11.0 * S())));
    double y = layout_.plot_top + cap;
    // Counts in the small size, so that "1000 near misses" fits the column.
    const auto line = [&](const std::string& text, Rgba colour, FontWeight weight = FontWeight::kRegular) {
      const int size = weight == FontWeight::kBold ? pens_.legend_px : small_px;
      canvas_.Text(left, y, FitText(text, size, right - left), size, colour, TextAlign::kLeft, weight);
      y += row;
    };
    const auto plural = [](std::size_t count, const char* one, const char* many) {
      return std::to_string(count) + " " + (count == 1 ? one : many);
    };
    std::size_t arrived = 0;
    for (const UavOutcome& outcome : result_.uavs) arrived += outcome.arrived ? 1 : 0;
    line("Fleet", theme_.text, FontWeight::kBold);
    line(plural(uavs_.size(), "UAV", "UAVs"), theme_.text);
    line(std::to_string(arrived) + " arrived", theme_.muted_text);
    const std::size_t collisions = static_cast<std::size_t>(std::max(0, result_.metrics.collisions));
    const std::size_t incursions = static_cast<std::size_t>(std::max(0, result_.metrics.incursions));
    line(plural(near_misses_.count, "near miss", "near misses"), near_misses_.count > 0 ? FromArray(kNearMissColour)
                                                                                         : theme_.muted_text);
    line(plural(collisions, "collision", "collisions"), collisions > 0 ? theme_.collision : theme_.muted_text);
    if (!scenario_.obstacles.empty() || incursions > 0) {
      line(plural(incursions, "incursion", "incursions"), incursions > 0 ? IncursionColour() : theme_.muted_text);
    }
    if (!options_.focus.empty()) {
      line("focus " + options_.focus, theme_.text);
      line("+" + plural(focus_group_.size() - 1, "neighbour", "neighbours"), theme_.muted_text);
    }
    if (options_.window) {
      line("t " + FormatShort((*options_.window)[0]) + "–" + FormatShort((*options_.window)[1]) + " s", theme_.text);
    }

    y += row * 0.4;
    line("Extra dist.", theme_.text, FontWeight::kBold);
    if (ByAltitude()) {
      // The paths carry altitude; the extra distance is told in figures, with the UAV to focus on.
      line("total " + FormatFixed(result_.metrics.extra_distance, 1) + " m", theme_.text);
      std::string worst;
      double largest = 0.0;
      for (const UavView& uav : uavs_) {
        if (ExtraDistanceOf(uav.id) > largest) {
          largest = ExtraDistanceOf(uav.id);
          worst = uav.id;
        }
      }
      line("max " + FormatFixed(largest, 1) + " m" + (worst.empty() ? "" : ", " + worst), theme_.text);
      y += row * 0.5;
    } else {
      // The colour bar: extra distance, 0 at the bottom.
      const double bar_top = y - cap;
      const double bar_height = 130.0 * S();
      const double bar_width = 14.0 * S();
      constexpr int kBands = 64;
      for (int k = 0; k < kBands; ++k) {
        const double top = bar_top + bar_height * k / kBands;
        const double bottom = bar_top + bar_height * (k + 1) / kBands;
        canvas_.Rect(left, top, left + bar_width, bottom + 0.5, RampColour(1.0 - (k + 0.5) / kBands));
      }
      canvas_.RectOutline(left, bar_top, left + bar_width, bar_top + bar_height, pens_.frame_width, theme_.frame);
      for (const double fraction : {0.0, 0.5, 1.0}) {
        const double tick_y = bar_top + bar_height * (1.0 - fraction);
        canvas_.Segment({left + bar_width, tick_y}, {left + bar_width + 4.0 * S(), tick_y}, pens_.frame_width,
                        theme_.frame);
        canvas_.Text(left + bar_width + 7.0 * S(), tick_y + canvas_.CapHeight(small_px) / 2.0,
                     FormatShort(ramp_top_ * fraction) + " m", small_px, theme_.muted_text);
      }
      y = bar_top + bar_height + cap + row * 0.9;
    }

    line("Key", theme_.text, FontWeight::kBold);
    const Rgba key = theme_.muted_text;
    const auto key_row = [&](const std::string& label, auto&& draw_symbol) {
      draw_symbol(Vec2(left + swatch / 2.0, y - cap / 2.0));
      canvas_.Text(text_left, y, FitText(label, pens_.legend_px, right - text_left), pens_.legend_px, key);
      y += row;
    };
    key_row(ByAltitude() ? "path (altitude)" : "path", [&](const Vec2& c) {
      if (ByAltitude()) {
        AltitudeSwatch(c, swatch, std::max(1.6 * S(), 0.8));
        return;
      }
      canvas_.Segment(c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0), std::max(1.2 * S(), 0.8), RampColour(0.5));
    });
    key_row("near miss", [&](const Vec2& c) {
      canvas_.Segment(c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0), pens_.closest_width,
                      FromArray(kNearMissColour));
      canvas_.Disc(c, std::max(3.5 * S(), 2.0), FromArray(kNearMissColour));
    });
    key_row("collision", [&](const Vec2& c) {
      canvas_.Ring(c, pens_.collision_min_radius * 0.6, pens_.collision_thickness * 0.8, theme_.collision);
    });
    if (!scenario_.obstacles.empty()) {
      key_row("incursion",
              [&](const Vec2& c) { canvas_.Cross(c, pens_.cross_arm * 0.7, pens_.cross_width, IncursionColour()); });
      key_row("obstacle", [&](const Vec2& c) {
        const double half = swatch / 2.0;
        const double inner = half * 0.55;
        canvas_.Rect(c.x() - half, c.y() - cap * 0.7, c.x() + half, c.y() + cap * 0.7, theme_.obstacle_buffer);
        canvas_.Rect(c.x() - inner, c.y() - cap * 0.4, c.x() + inner, c.y() + cap * 0.4, theme_.obstacle_fill);
      });
    }
    PaintScaleBar(left, right);
    if (options_.geodetic) PaintNorthArrow(left);
  }


  // ---- An animation frame (mission_animation.h) ----

  Rgba FrameColour(const UavView& uav) const {
    if (uavs_.size() < kFleetViewMinUavs) return uav.colour;
    return RampColour(ExtraDistanceOf(uav.id) / ramp_top_);
  }

  void PaintAnimationFrameImpl(const FrameState& frame) {
    for (const UavOutcome& outcome : result_.uavs) {
      extra_by_id_[outcome.id] = std::isfinite(outcome.extra_distance) ? std::max(0.0, outcome.extra_distance) : 0.0;
    }
    double largest = 0.0;
    for (const auto& [id, extra] : extra_by_id_) largest = std::max(largest, extra);
    ramp_top_ = largest > 0.0 ? NiceStep(largest) : 1.0;

    canvas_.Clear(theme_.background);
    PaintArea();
    PaintObstacles();
    const double ppm = layout_.pixels_per_metre;
    const double dot = std::max(2.5 * S(), 1.5);
    const double trail_width = std::max(1.3 * S(), 0.8);
    const double ring_width = std::max(1.0 * S(), 0.7);
    std::unordered_map<std::string, double> half_required;
    for (const UavSpec& spec : scenario_.uavs) half_required[spec.id] = RequiredDistance(scenario_, spec, spec) / 2.0;
    canvas_.SetClip(std::array<double, 4>{layout_.plot_left, layout_.plot_top, PlotRight(), PlotBottom()});
    std::size_t airborne = 0;
    // Trails first, then rings and dots, so that no trail covers a UAV.
    for (const UavView& uav : uavs_) {
      if (uav.trajectory == nullptr || frame.step >= uav.trajectory->true_pos.size()) continue;
      const std::vector<Vec2>& points = uav.trajectory->true_pos;
      const std::size_t first = frame.step > static_cast<std::size_t>(frame.trail_steps)
                                    ? frame.step - static_cast<std::size_t>(frame.trail_steps)
                                    : 0;
      const Rgba colour = FrameColour(uav);
      for (std::size_t i = first; i < frame.step; ++i) {
        if (!points[i].allFinite() || !points[i + 1].allFinite()) continue;
        const double age = static_cast<double>(frame.step - i) / (frame.trail_steps + 1);
        canvas_.Segment(Px(points[i]), Px(points[i + 1]), trail_width, WithAlpha(colour, 0.7 * (1.0 - age)));
      }
    }
    for (const UavView& uav : uavs_) {
      if (uav.trajectory == nullptr || frame.step >= uav.trajectory->true_pos.size()) continue;
      const Vec2& position = uav.trajectory->true_pos[frame.step];
      if (!position.allFinite()) continue;
      ++airborne;
      const Rgba colour = FrameColour(uav);
      const auto half = half_required.find(uav.id);
      const double ring = (half == half_required.end() ? uav.radius : half->second) * ppm;
      if (ring >= dot + ring_width) canvas_.Ring(Px(position), ring, ring_width, WithAlpha(colour, 0.6));
      canvas_.Disc(Px(position), std::max(dot, uav.radius * ppm), colour);
    }
    const Rgba near_miss = FromArray(kNearMissColour);
    std::size_t collisions_now = 0;
    for (const FramePair& pair : frame.close) {
      const Trajectory& a = result_.trajectories[pair.a];
      const Trajectory& b = result_.trajectories[pair.b];
      const double d_th = RadiusOf(a.id) + RadiusOf(b.id);
      const bool collision = pair.distance < d_th;
      collisions_now += collision ? 1 : 0;
      const Rgba colour = collision ? theme_.collision : near_miss;
      const Vec2 pa = Px(a.true_pos[frame.step]);
      const Vec2 pb = Px(b.true_pos[frame.step]);
      canvas_.Segment(pa, pb, pens_.closest_width * 1.5, colour);
      for (const Vec2& centre : {pa, pb}) {
        canvas_.Ring(centre, std::max(pair.required / 2.0 * ppm, dot + 2.0 * S()), pens_.closest_width * 1.5, colour);
        canvas_.Disc(centre, dot, colour);
      }
    }
    for (const CollisionEvent& collision : result_.collision_events) {
      if (!collision.position.allFinite() || !(std::abs(collision.t - frame.t) <= frame.tau / 2.0)) continue;
      canvas_.Ring(Px(collision.position), std::max(7.0 * S(), collision.distance * ppm), pens_.collision_thickness,
                   theme_.collision);
    }
    canvas_.SetClip(std::nullopt);
    PaintTitle();

    // The legend column: the clock and what is happening now.
    const double left = PlotRight() + 20.0 * S();
    const double right = layout_.width - 10.0 * S();
    if (right - left >= 10.0 * S()) {
      const double row = 20.0 * S();
      const double cap = canvas_.CapHeight(pens_.legend_px);
      double y = layout_.plot_top + cap;
      const auto line = [&](const std::string& text, Rgba colour, FontWeight weight = FontWeight::kRegular) {
        canvas_.Text(left, y, FitText(text, pens_.legend_px, right - left), pens_.legend_px, colour, TextAlign::kLeft,
                     weight);
        y += row;
      };
      line("t = " + FormatFixed(frame.t, 1) + " s", theme_.text, FontWeight::kBold);
      line("step " + std::to_string(frame.step) + " / " + std::to_string(frame.last_step), theme_.muted_text);
      line(std::to_string(airborne) + " in the air", theme_.text);
      const std::size_t near_now = frame.close.size() - collisions_now;
      line(std::to_string(near_now) + " near now", near_now > 0 ? near_miss : theme_.muted_text);
      line(std::to_string(collisions_now) + " colliding", collisions_now > 0 ? theme_.collision : theme_.muted_text);
      line(std::to_string(frame.near_misses_so_far) + " so far", theme_.muted_text);
      y += row * 0.5;
      line("Key", theme_.text, FontWeight::kBold);
      const double swatch = 24.0 * S();
      const double text_left = left + swatch + 8.0 * S();
      const auto key_row = [&](const std::string& label, auto&& draw_symbol) {
        draw_symbol(Vec2(left + swatch / 2.0, y - cap / 2.0));
        canvas_.Text(text_left, y, FitText(label, pens_.legend_px, right - text_left), pens_.legend_px,
                     theme_.muted_text);
        y += row;
      };
      const Rgba key = theme_.muted_text;
      key_row("UAV", [&](const Vec2& c) {
        canvas_.Ring(c, dot * 2.4, ring_width, WithAlpha(key, 0.6));
        canvas_.Disc(c, dot, key);
      });
      key_row("near", [&](const Vec2& c) {
        canvas_.Segment(c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0), pens_.closest_width * 1.5, near_miss);
      });
      key_row("collision", [&](const Vec2& c) {
        canvas_.Segment(c - Vec2(swatch / 2.0, 0), c + Vec2(swatch / 2.0, 0), pens_.closest_width * 1.5,
                        theme_.collision);
      });
      PaintScaleBar(left, right);
      if (options_.geodetic) PaintNorthArrow(left);
    }
  }

  Canvas& canvas_;
  const Scenario& scenario_;
  const MissionResult& result_;
  const RenderOptions& options_;
  const MissionLayout& layout_;
  const Theme& theme_;
  const Pens pens_;
  std::vector<UavView> uavs_;
  std::unordered_map<std::string, std::size_t> index_by_id_;
  std::vector<PixelRect> placed_labels_;
  struct VisibleObstacle {
    std::size_t index;                        ///< into scenario.obstacles
    std::vector<std::vector<Vec2>> rings;     ///< polygon: outer then holes, px
  };
  std::vector<VisibleObstacle> visible_obstacles_;
  std::string closest_label_;
  Vec2 closest_anchor_ = Vec2::Zero();
  std::string safety_label_;
  Vec2 safety_anchor_ = Vec2::Zero();
  std::unordered_map<std::string, std::vector<double>> flown_by_id_;  ///< 3D: DistanceFlown by UAV
  // Fleet view.
  std::unordered_map<std::string, double> extra_by_id_;
  std::unordered_set<std::string> focus_group_;
  double ramp_top_ = 1.0;
  NearMisses near_misses_;
  std::size_t shown_near_misses_ = 0;
};

}  // namespace

void PaintAnimationFrame(Canvas& canvas, const Scenario& scenario, const MissionResult& result,
                         const RenderOptions& options, const MissionLayout& layout, const FrameState& frame) {
  MissionPainter(canvas, scenario, result, options, layout).PaintFrame(frame);
}

void PaintMission(Canvas& canvas, const Scenario& scenario, const MissionResult& result, const RenderOptions& options,
                  const MissionLayout& layout) {
  MissionPainter(canvas, scenario, result, options, layout).Paint();
}

}  // namespace ecaso::render
