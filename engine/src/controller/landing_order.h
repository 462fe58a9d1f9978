// The landing order (docs/method.md, "Landing order"): pads closer than the required separation
// cannot both be occupied, so the UAV due first lands first, and one whose pad lies too near an
// earlier UAV's flies to a hold point clear of it until that UAV has landed.
#pragma once

#include "ecaso/planner.h"
#include "step/spatial_grid.h"

#include <functional>
#include <optional>
#include <vector>

namespace ecaso::internal {

class LandingOrder {
 public:
  /// Added to the required separation around an earlier UAV's pad: a UAV that hovers short of
  /// its own pad still leaves the other room, m.
  static constexpr double kHoldMargin = 1.0;

  /// The hold distance a pair of problem UAVs must keep, without the margin, for pads `distance` apart, m.
  using Required = std::function<double(int a, int b, double distance)>;

  /// Each UAV's straight-line flight time to its own target at v_max from its first fix after
  /// (re)targeting, s, per slot: the order's key (sooner lands first; ties go by slot).
  void Join() { keys_.push_back(0.0); }
  void Leave(int slot) { keys_.erase(keys_.begin() + slot); }
  void SetKey(int slot, double seconds) { keys_[static_cast<std::size_t>(slot)] = seconds; }

  /// Replaces the target of each problem UAV that must wait by its hold point. `slot_of` maps
  /// problem indices to slots; `reach` bounds every pair's hold distance less the margin, m.
  /// Returns how many UAVs were sent to a hold point.
  int Assign(StepProblem& problem, const std::vector<int>& slot_of, double reach, double tau, const Required& required);

 private:
  struct Blocker {
    int index = 0;      // problem index of the UAV that lands earlier
    double hold = 0.0;  // distance to keep from its pad, m
  };
  void Rank(const std::vector<int>& slot_of);
  void FindBlockers(const StepProblem& problem, int b, double tau, const Required& required);
  bool ClearOfAll(const Vec2& point) const;
  bool OffApproaches(const StepProblem& problem, const Vec2& point) const;
  std::optional<Vec2> HoldPoint(const StepProblem& problem, const Vec2& target, double hold_radius) const;

  std::vector<double> keys_;       // per slot
  std::vector<Vec2> targets_;      // per problem index: own targets, replaced in index order by hold points
  std::vector<int> order_;         // problem indices in landing order
  std::vector<int> landing_rank_;  // problem index -> place in the landing order (0 lands first)
  std::vector<Blocker> blockers_;
  UniformGrid grid_;
};

}  // namespace ecaso::internal
