// The mission as one self-contained HTML replay page: the trajectories, the zones and a canvas
// player (play, pause, time slider, speed, hover for a UAV's id, speed and estimate, the rings of
// half the required distance, the close pairs lit). Inline script and style only: the page makes
// no network request.
//
// Compact: positions in decimetres, each UAV's path as its first point and then per-step deltas,
// little-endian int16 (int32 for a UAV whose steps exceed 3.2 km), base64; estimates as their
// offset from the true position the same way; close pairs (fleet_view.h) as uint32 quadruples
// (step, a, b, collision). About 11 bytes per UAV-step: 1,000 UAVs x 600 steps is about 7 MB.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <cstddef>
#include <string>

namespace ecaso::render {

/// At most this many close pair-steps are embedded (the first in time); the page says how many
/// there were.
inline constexpr std::size_t kMaxHtmlClosePairs = 200000;

/// An upper bound on the page's bytes for a mission of `uavs` UAVs flying `points` trajectory
/// points each, with `obstacle_vertices` vertices in its zones (ids at most 256 bytes).
std::size_t HtmlByteBound(std::size_t uavs, std::size_t points, std::size_t obstacle_vertices);
/// The same bound for a scenario before it flies: every UAV may fly all max_steps.
std::size_t HtmlByteBound(const ecaso::Scenario& scenario);

/// The page, UTF-8. Deterministic: the same input gives the same bytes.
std::string RenderMissionHtml(const ecaso::Scenario& scenario, const ecaso::MissionResult& result);

}  // namespace ecaso::render
