#include "controller/risk_budget.h"

#include "ecaso/validation.h"

#include <algorithm>
#include <cmath>

namespace ecaso::internal {

double BudgetGridEpsilon(double epsilon) {
  if (!(epsilon > kMinEpsilon)) return kMinEpsilon;
  const double capped = std::min(epsilon, 0.5);
  // The exponent k of 10^(-k / g), rounded up so that the grid value stays at most `capped`;
  // the small tolerance keeps an exact grid value on itself.
  const double k = std::ceil(-std::log10(capped) * kBudgetGridPerDecade - 1e-9);
  double value = std::pow(10.0, -k / kBudgetGridPerDecade);
  if (value > capped) value = std::pow(10.0, -(k + 1.0) / kBudgetGridPerDecade);
  return std::max(value, kMinEpsilon);
}

StepBudget RiskBudget::Plan(double steps_left, int uavs) const {
  StepBudget b;
  b.active = true;
  b.remaining = remaining_;
  b.forecast_steps = std::max(1.0, steps_left);
  b.share = std::max(0.0, remaining_) / b.forecast_steps;
  b.limit = std::max(b.share, kBudgetBorrow * std::max(0.0, remaining_));
  double epsilon = b.share / std::max(1, uavs);
  if (spent_once_) {
    // Risk goes where it buys detour: an epsilon whose events spent little of their share is
    // raised, one that overspent is lowered, the step's events weighed by what they spent.
    const double change = last_spent_ > 0.0 ? kBudgetAim * b.share / last_spent_ : kBudgetStepChange;
    epsilon = last_epsilon_ * std::clamp(change, 1.0 / kBudgetStepChange, kBudgetStepChange);
  }
  // One event planned at epsilon may spend about epsilon (a young filter's error is the GPS's):
  // no step's epsilon exceeds its share.
  b.epsilon = BudgetGridEpsilon(std::min(epsilon, b.share));
  return b;
}

double RiskBudget::Replan(double epsilon, double share, double spent) {
  const double scale = spent > 0.0 ? kBudgetReplanMargin * share / spent : 1.0;
  // One grid step down at least, so that a re-plan never repeats the plan it replaces.
  const double lower = BudgetGridEpsilon(epsilon * std::pow(10.0, -1.0 / kBudgetGridPerDecade) * (1.0 + 1e-9));
  return std::min(lower, BudgetGridEpsilon(epsilon * std::min(scale, 1.0)));
}

double StepCharge(double spent, const StepBudget& step) {
  // A step over its limit is charged its share only: its excess over that is the result's
  // overrun, and the steps after it keep their own shares of what is left.
  return spent <= step.limit ? spent : step.share;
}

void RiskBudget::Spend(const StepRisk& risk, const StepBudget& step, bool irreducible) {
  remaining_ -= StepCharge(risk.Total(), step);
  spent_once_ = true;
  last_epsilon_ = step.epsilon;
  last_spent_ = irreducible ? kBudgetAim * step.share : risk.Total();
}

}  // namespace ecaso::internal
