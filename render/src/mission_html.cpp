// RenderMissionHtml: the mission's data as compact JSON inside a page template with its player.
#include "ecaso/render/mission_html.h"

#include "ecaso/render/fleet_view.h"
#include "ecaso/render/mission_layout.h"
#include "mission_html_player.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace ecaso::render {
namespace {

constexpr double kUnitsPerMetre = 10.0;  // decimetres

std::string Base64(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t a = bytes[i];
    const std::uint32_t b = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const std::uint32_t c = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t triple = (a << 16) | (b << 8) | c;
    out.push_back(kAlphabet[(triple >> 18) & 63]);
    out.push_back(kAlphabet[(triple >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kAlphabet[(triple >> 6) & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? kAlphabet[triple & 63] : '=');
  }
  return out;
}

std::int64_t Quantise(double metres) {
  if (!std::isfinite(metres)) return 0;
  const double units = std::round(metres * kUnitsPerMetre);
  return static_cast<std::int64_t>(std::clamp(units, -1e15, 1e15));
}

/// Little-endian integers of `width` bytes (2 or 4).
void Append(std::vector<std::uint8_t>& out, std::int64_t value, int width) {
  const auto bits = static_cast<std::uint32_t>(static_cast<std::int32_t>(value));
  for (int k = 0; k < width; ++k) out.push_back(static_cast<std::uint8_t>((bits >> (8 * k)) & 0xFF));
}

/// Values as int16 when all fit, else int32; returns the width used.
int PackIntegers(const std::vector<std::int64_t>& values, std::vector<std::uint8_t>& out) {
  const bool narrow = std::all_of(values.begin(), values.end(), [](std::int64_t v) {
    return v >= std::numeric_limits<std::int16_t>::min() && v <= std::numeric_limits<std::int16_t>::max();
  });
  const bool fits32 = std::all_of(values.begin(), values.end(), [](std::int64_t v) {
    return v >= std::numeric_limits<std::int32_t>::min() && v <= std::numeric_limits<std::int32_t>::max();
  });
  const int width = narrow ? 2 : 4;
  out.reserve(values.size() * width);
  for (const std::int64_t v : values) {
    Append(out, fits32 ? v : std::clamp<std::int64_t>(v, std::numeric_limits<std::int32_t>::min(),
                                                       std::numeric_limits<std::int32_t>::max()),
           width);
  }
  return width;
}

nlohmann::json RingJson(const Ring& ring) {
  nlohmann::json flat = nlohmann::json::array();
  for (const Vec2& p : ring) {
    flat.push_back(Quantise(p.x()));
    flat.push_back(Quantise(p.y()));
  }
  return flat;
}

}  // namespace

std::size_t HtmlByteBound(const ecaso::Scenario& scenario) {
  std::size_t vertices = 0;
  for (const ecaso::Obstacle& obstacle : scenario.obstacles) {
    vertices += obstacle.outer.size();
    for (const ecaso::Ring& hole : obstacle.holes) vertices += hole.size();
  }
  return HtmlByteBound(scenario.uavs.size(), static_cast<std::size_t>(scenario.max_steps) + 1, vertices);
}

std::size_t HtmlByteBound(std::size_t uavs, std::size_t points, std::size_t obstacle_vertices) {
  const std::size_t per_step = 22;  // two int32 pairs in base64, rounded up
  return 65536 + uavs * (points * per_step + 256 * 6 + 256) + kMaxHtmlClosePairs * 22 + obstacle_vertices * 48;
}

std::string RenderMissionHtml(const Scenario& scenario, const MissionResult& result) {
  nlohmann::json data;
  data["name"] = !scenario.name.empty() ? scenario.name : result.name;
  data["tau"] = scenario.tau;
  data["unit"] = kUnitsPerMetre;
  const WorldBox box = ComputeWorldBox(scenario, result);
  data["box"] = {Quantise(box.min.x()), Quantise(box.min.y()), Quantise(box.max.x()), Quantise(box.max.y())};
  data["status"] = AsString(result.status);
  data["collisions"] = result.metrics.collisions;

  std::unordered_map<std::string, const UavSpec*> spec_of;
  for (const UavSpec& spec : scenario.uavs) spec_of.emplace(spec.id, &spec);
  std::unordered_map<std::string, double> extra_of;
  for (const UavOutcome& outcome : result.uavs) extra_of.emplace(outcome.id, outcome.extra_distance);
  std::size_t points = 0;
  nlohmann::json uavs = nlohmann::json::array();
  for (const Trajectory& trajectory : result.trajectories) {
    const std::size_t n = trajectory.true_pos.size();
    points = std::max(points, n);
    const auto spec = spec_of.find(trajectory.id);
    const double radius = spec == spec_of.end() ? 0.5 : spec->second->radius;
    const double required =
        spec == spec_of.end() ? 2.0 * radius : RequiredDistance(scenario, *spec->second, *spec->second);
    std::vector<std::int64_t> deltas, offsets;
    std::int64_t x = 0, y = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t qx = Quantise(trajectory.true_pos[i].x());
      const std::int64_t qy = Quantise(trajectory.true_pos[i].y());
      if (i > 0) {
        deltas.push_back(qx - x);
        deltas.push_back(qy - y);
      }
      x = qx;
      y = qy;
      // The estimate after step i's fix, as an offset from the true position; the last point has none.
      const bool has_estimate = i < trajectory.estimate.size() && trajectory.estimate[i].allFinite();
      offsets.push_back(has_estimate ? Quantise(trajectory.estimate[i].x()) - qx : 0);
      offsets.push_back(has_estimate ? Quantise(trajectory.estimate[i].y()) - qy : 0);
    }
    std::vector<std::uint8_t> delta_bytes, offset_bytes;
    const int delta_width = PackIntegers(deltas, delta_bytes);
    const int offset_width = PackIntegers(offsets, offset_bytes);
    nlohmann::json uav;
    uav["id"] = trajectory.id;
    uav["n"] = n;
    uav["r"] = radius;
    uav["req"] = required;
    uav["extra"] = extra_of.count(trajectory.id) > 0 ? extra_of[trajectory.id] : 0.0;
    uav["x0"] = n > 0 ? Quantise(trajectory.true_pos[0].x()) : 0;
    uav["y0"] = n > 0 ? Quantise(trajectory.true_pos[0].y()) : 0;
    uav["dw"] = delta_width;
    uav["d"] = Base64(delta_bytes);
    uav["ew"] = offset_width;
    uav["e"] = trajectory.estimate.empty() ? std::string() : Base64(offset_bytes);
    uavs.push_back(std::move(uav));
  }
  data["uavs"] = std::move(uavs);
  data["points"] = points;

  nlohmann::json zones = nlohmann::json::array();
  for (const Obstacle& obstacle : scenario.obstacles) {
    nlohmann::json zone;
    zone["name"] = obstacle.name;
    zone["buffer"] = Quantise(obstacle.buffer);
    if (obstacle.shape == ObstacleShape::kCircle) {
      zone["c"] = {Quantise(obstacle.center.x()), Quantise(obstacle.center.y())};
      zone["r"] = Quantise(obstacle.radius);
    } else {
      nlohmann::json rings = nlohmann::json::array({RingJson(obstacle.outer)});
      for (const Ring& hole : obstacle.holes) rings.push_back(RingJson(hole));
      zone["rings"] = std::move(rings);
    }
    zones.push_back(std::move(zone));
  }
  data["zones"] = std::move(zones);

  std::vector<std::int64_t> close;
  std::size_t close_count = 0;
  ForEachClosePair(scenario, result, [&](std::size_t step, std::size_t a, std::size_t b, double distance, double) {
    ++close_count;
    if (close_count > kMaxHtmlClosePairs) return;
    const double d_th = (spec_of.count(result.trajectories[a].id) ? spec_of[result.trajectories[a].id]->radius : 0.5) +
                        (spec_of.count(result.trajectories[b].id) ? spec_of[result.trajectories[b].id]->radius : 0.5);
    close.insert(close.end(), {static_cast<std::int64_t>(step), static_cast<std::int64_t>(a),
                               static_cast<std::int64_t>(b), distance < d_th ? 1 : 0});
  });
  std::vector<std::uint8_t> close_bytes;
  close_bytes.reserve(close.size() * 4);
  for (const std::int64_t v : close) Append(close_bytes, v, 4);
  data["close"] = Base64(close_bytes);
  data["close_count"] = close_count;

  // "</" would end the script element early.
  std::string json = data.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
  std::string escaped;
  escaped.reserve(json.size());
  for (std::size_t i = 0; i < json.size(); ++i) {
    if (json[i] == '<') {
      escaped += "\\u003c";
    } else {
      escaped.push_back(json[i]);
    }
  }
  std::string page(kPlayerHead);
  page += escaped;
  page += kPlayerTail;
  return page;
}

}  // namespace ecaso::render
