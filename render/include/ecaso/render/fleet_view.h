// The fleet view of the mission picture (View::kFleet), and the conflicts it draws.
//
// Paths are thin (1.2 px at 1024) and translucent (alpha kFleetPathAlpha), coloured by the UAV's
// extra distance (path length minus its straight or route distance) on a ramp from
// kFleetRampLow (no extra distance) to kFleetRampHigh (the colour bar's top, the largest extra
// distance rounded up to 1, 2 or 5 times a power of ten), linear in RGB. Drawn on top, in this
// order: each near miss (below) as a line between the pair and a disc at their midpoint
// (kNearMissColour, with a halo in the background colour); each collision as a red ring; each
// incursion as a purple X. The legend column holds the fleet's counts, the colour bar and a key.
// With a focus, the other UAVs' paths are drawn in a neutral grey at a third of the alpha and only
// conflicts involving the focus are drawn; with a window only the paths and conflicts between its
// times.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ecaso::render {

/// Light background; on dark the ramp runs from (62, 74, 94) to (158, 218, 255).
inline constexpr std::array<std::uint8_t, 3> kFleetRampLow = {150, 190, 220};
inline constexpr std::array<std::uint8_t, 3> kFleetRampHigh = {8, 48, 107};
inline constexpr double kFleetPathAlpha = 0.55;
/// Orange on both backgrounds: apart from the blue ramp and the collision red.
inline constexpr std::array<std::uint8_t, 3> kNearMissColour = {240, 140, 0};
/// At most this many near misses are kept (the first in time); the legend counts them all.
inline constexpr std::size_t kMaxNearMisses = 5000;

/// One stretch of consecutive steps during which a pair's true centres were closer than the
/// pair's required distance, told by its closest step.
struct NearMiss {
  std::string a;
  std::string b;
  double t = 0.0;  ///< time of the closest step, s
  Vec2 position_a = Vec2::Zero();
  Vec2 position_b = Vec2::Zero();
  double distance = 0.0;  ///< m, at t
  double required = 0.0;  ///< m
};

struct NearMisses {
  std::vector<NearMiss> events;  ///< by time, at most kMaxNearMisses
  std::size_t count = 0;         ///< all of them
};

/// The distance a pair is required to keep: max(lambda, r_a + r_b), lambda the safety distance
/// of the scenario's epsilon with s = sqrt(sigma_a^2 + sigma_b^2) (ComputeSafetyDistance). In 3D
/// the larger of that and the same with the vertical sigmas, s = sqrt(sigma_v,a^2 + sigma_v,b^2),
/// a stand-in for the planner's ball about the pair, and every distance below (near misses,
/// close pairs, the focus's neighbours) is the 3D distance of the true centres.
double RequiredDistance(const Scenario& scenario, const UavSpec& a, const UavSpec& b);

/// Calls visit(step, a, b, distance, required) for every step and every pair of trajectories (a < b,
/// indices into result.trajectories) whose true centres at that step are closer than the pair's
/// required distance, steps in order. Trajectories of UAVs the scenario does not list are skipped.
using ClosePairVisitor = std::function<void(std::size_t step, std::size_t a, std::size_t b, double distance,
                                            double required)>;
void ForEachClosePair(const Scenario& scenario, const MissionResult& result, const ClosePairVisitor& visit);

/// Every near miss of the flown trajectories, checked at each step's true positions (a UAV is
/// present from its first to its last trajectory point). Pairs with a UAV the scenario does not
/// list are skipped. O(steps x UAVs) with a uniform grid of the largest required distance.
NearMisses FindNearMisses(const Scenario& scenario, const MissionResult& result);

}  // namespace ecaso::render
