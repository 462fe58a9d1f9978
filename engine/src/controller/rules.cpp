#include "controller/rules.h"

namespace ecaso::internal {

RuleSet ActiveRules(const ControllerSettings& settings) {
  const PlannerSettings& p = settings.planner;
  const RuleSwitches& s = p.rules;
  const bool planning = p.method != PlannerMethod::kNone;
  const bool qp = p.method == PlannerMethod::kQp;
  // paper-q2 reproduces the printed method as it was: without the requirement rules.
  const bool correct = p.chance_formula == ChanceFormula::kCorrectQ1;
  RuleSet on{};
  auto set = [&](ControllerRule rule, bool value) { on[static_cast<std::size_t>(rule)] = value; };
  set(ControllerRule::kSingleFix, s.single_fix && correct && p.uncertainty == UncertaintySource::kGps &&
                                      planning && p.method != PlannerMethod::kFixedMargin);
  set(ControllerRule::kYoungFilter, s.young_filter && correct && qp);
  set(ControllerRule::kLandingOrder, settings.arrival_priority && planning);
  set(ControllerRule::kCriticalPath, s.critical_path && qp);
  set(ControllerRule::kSwapLookAhead, s.swap_look_ahead && qp);
  set(ControllerRule::kSwapPlan, p.swap_plan && qp);
  set(ControllerRule::kStallRule, s.stall_rule && qp);
  set(ControllerRule::kSidesUnknown, s.sides_unknown && qp);
  set(ControllerRule::kRoundabout, p.roundabout_deg > 0.0 && planning);
  // The airspace's rules have no switch: without them an obstacle or a waypoint is not kept.
  set(ControllerRule::kRoute, planning);
  set(ControllerRule::kKeepOut, planning);
  set(ControllerRule::kEscape, planning);
  set(ControllerRule::kIntruder, s.intruder && planning);
  // No switch: a track without fixes is not kept for ever (without planning nothing avoids it).
  set(ControllerRule::kLostTrack, planning);
  // 3D (docs/method.md, "qp in 3D"): the rules that plan in the plane are off; those the
  // validation refuses in 3D (waypoints under qp, non-cooperative UAVs) never meet one. The
  // airspace's rules act on prisms (docs/method.md, "Prisms in 3D").
  if (settings.dimensions == 3)
    for (const ControllerRule rule : {ControllerRule::kLandingOrder, ControllerRule::kCriticalPath, ControllerRule::kSwapLookAhead,
                                      ControllerRule::kSwapPlan, ControllerRule::kRoundabout, ControllerRule::kIntruder,
                                      ControllerRule::kLostTrack})
      set(rule, false);
  return on;
}

}  // namespace ecaso::internal
