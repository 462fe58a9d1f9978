#include "controller/landing_order.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace ecaso::internal {
namespace {

double FlightTime(const PlanningUav& uav, const Vec2& target) { return (target - uav.position).norm() / uav.v_max; }

}  // namespace

int LandingOrder::Assign(StepProblem& problem, const std::vector<int>& slot_of, double reach, double tau,
                         const Required& required) {
  const int n = static_cast<int>(problem.uavs.size());
  targets_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) targets_[static_cast<std::size_t>(i)] = problem.uavs[static_cast<std::size_t>(i)].target;
  if (n < 2) return 0;
  const double hold_radius = reach + kHoldMargin;
  Rank(slot_of);
  // Hold points lie within 2 hold_radius of the UAV's own target, so every pad they must clear
  // lies within 3 hold_radius of it: one cell of this grid.
  grid_.Build(targets_, 3.0 * hold_radius);
  int held = 0;
  for (int b = 0; b < n; ++b) {
    const Vec2 target = targets_[static_cast<std::size_t>(b)];
    FindBlockers(problem, b, tau, required);
    if (ClearOfAll(target)) continue;
    // No clear point nearby is possible only in a crowd of pads; waiting where it is stays admissible.
    targets_[static_cast<std::size_t>(b)] =
        HoldPoint(problem, target, hold_radius).value_or(problem.uavs[static_cast<std::size_t>(b)].position);
    ++held;
  }
  for (int i = 0; i < n; ++i) problem.uavs[static_cast<std::size_t>(i)].target = targets_[static_cast<std::size_t>(i)];
  return held;
}

// The UAV due first lands first: ranked by the scenario's order, one with a short flight waited
// at a hold point for a long one whose pad was near its own.
void LandingOrder::Rank(const std::vector<int>& slot_of) {
  const std::size_t n = slot_of.size();
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  std::sort(order_.begin(), order_.end(), [&](int x, int y) {
    const double key_x = keys_[static_cast<std::size_t>(slot_of[x])], key_y = keys_[static_cast<std::size_t>(slot_of[y])];
    return key_x != key_y ? key_x < key_y : slot_of[x] < slot_of[y];
  });
  landing_rank_.resize(n);
  for (std::size_t place = 0; place < n; ++place) landing_rank_[static_cast<std::size_t>(order_[place])] = static_cast<int>(place);
}

// The earlier-landing active UAVs whose pads lie near b's, each with its hold distance, in index order.
void LandingOrder::FindBlockers(const StepProblem& problem, int b, double tau, const Required& required) {
  const Vec2 target = targets_[static_cast<std::size_t>(b)];
  blockers_.clear();
  grid_.ForEachNear(target, [&](int a) {
    if (landing_rank_[static_cast<std::size_t>(a)] >= landing_rank_[static_cast<std::size_t>(b)]) return;
    const Vec2& pad = targets_[static_cast<std::size_t>(a)];
    const double hold = required(a, b, (pad - target).norm()) + kHoldMargin;
    // a holds b back only while b could come within its hold distance before a lands (a step of
    // margin): held from afar, b was sent to a hold point that could lie behind it. The test is
    // made again each step, so a late a still holds b.
    const PlanningUav& first = problem.uavs[static_cast<std::size_t>(a)];
    const PlanningUav& second = problem.uavs[static_cast<std::size_t>(b)];
    const double first_lands = FlightTime(first, first.target);
    const double second_comes_near = std::max(0.0, (second.position - first.target).norm() - hold) / second.v_max;
    if (second_comes_near > first_lands + tau) return;
    blockers_.push_back({a, hold});
  });
  std::sort(blockers_.begin(), blockers_.end(), [](const Blocker& x, const Blocker& y) { return x.index < y.index; });
}

bool LandingOrder::ClearOfAll(const Vec2& point) const {
  for (const Blocker& blocker : blockers_)
    if ((point - targets_[static_cast<std::size_t>(blocker.index)]).norm() < blocker.hold * (1.0 - 1e-12)) return false;
  return true;
}

// Off each blocking UAV's straight approach to its pad: constraint (5) lets no UAV step farther
// from its target, so a holder on that line can block it for good.
bool LandingOrder::OffApproaches(const StepProblem& problem, const Vec2& point) const {
  for (const Blocker& blocker : blockers_) {
    const Vec2& pad = targets_[static_cast<std::size_t>(blocker.index)];
    const Vec2& from = problem.uavs[static_cast<std::size_t>(blocker.index)].position;
    const Vec2 segment = pad - from;
    const double length2 = segment.squaredNorm();
    const double along = length2 > 0.0 ? std::clamp((point - from).dot(segment) / length2, 0.0, 1.0) : 0.0;
    if ((point - (from + along * segment)).norm() < blocker.hold) return false;
  }
  return true;
}

// The nearest clear candidate, preferably off the approaches: straight out from each blocking pad
// through b's own, then rings around it.
std::optional<Vec2> LandingOrder::HoldPoint(const StepProblem& problem, const Vec2& target, double hold_radius) const {
  std::optional<Vec2> hold_point, hold_point_on_approach;
  double best = std::numeric_limits<double>::infinity(), best_on_approach = best;
  auto consider = [&](const Vec2& point) {
    const double distance = (point - target).norm();
    if (!ClearOfAll(point)) return;
    if (OffApproaches(problem, point)) {
      if (distance < best) {
        best = distance;
        hold_point = point;
      }
    } else if (distance < best_on_approach) {
      best_on_approach = distance;
      hold_point_on_approach = point;
    }
  };
  for (const Blocker& blocker : blockers_) {
    const Vec2& pad = targets_[static_cast<std::size_t>(blocker.index)];
    const Vec2 away = target - pad;
    const Vec2 direction = away.norm() > 1e-9 ? Vec2(away.normalized()) : Vec2::UnitX();
    consider(pad + direction * (blocker.hold * (1.0 + 1e-9)));
  }
  for (int ring = 1; ring <= 4 && !hold_point; ++ring)
    for (int k = 0; k < 16; ++k) {
      const double angle = 2.0 * M_PI * k / 16.0;
      consider(target + 0.5 * ring * hold_radius * Vec2(std::cos(angle), std::sin(angle)));
    }
  return hold_point ? hold_point : hold_point_on_approach;
}

}  // namespace ecaso::internal
