// The mission budget (docs/method.md, "Mission budget"): what is left of delta, each step's
// share of it, and the per-event epsilon the step is planned at.
#pragma once

#include "ecaso/controller.h"

namespace ecaso::internal {

/// eps_t lies on a log grid of this many values per decade (rounded down): few safety-distance
/// cache entries, and the same eps_t on every machine.
inline constexpr int kBudgetGridPerDecade = 8;
/// The forecast of the steps left: the slowest UAV's straight flight time at v_max, times this.
inline constexpr double kBudgetForecastSlack = 1.5;
/// Each step's epsilon is the last one's times kBudgetAim share / (last step's ledger), within
/// [1 / kBudgetStepChange, kBudgetStepChange] of it.
inline constexpr double kBudgetAim = 0.8;
inline constexpr double kBudgetStepChange = 10.0;
/// Re-plans of a step whose ledger exceeds its share, each at eps_t times share / ledger times
/// kBudgetReplanMargin.
inline constexpr int kBudgetReplans = 2;
inline constexpr double kBudgetReplanMargin = 0.8;
/// A step still over its share after its re-plans may borrow from the steps after it: it is kept
/// while its ledger is at most this fraction of what is left (or its share, if more).
inline constexpr double kBudgetBorrow = 0.25;

/// The largest grid value 10^(-k / kBudgetGridPerDecade) at most `epsilon`, within [kMinEpsilon, 0.5].
double BudgetGridEpsilon(double epsilon);

/// What a step that spent `spent` is charged: its ledger within its limit, else its share.
double StepCharge(double spent, const StepBudget& step);

class RiskBudget {
 public:
  explicit RiskBudget(double mission) : remaining_(mission) {}

  double remaining() const { return remaining_; }
  /// The step's share and epsilon for a forecast of `steps_left` (>= 1) steps, from the last
  /// step's epsilon and ledger; the first step's epsilon is its share over `uavs`.
  StepBudget Plan(double steps_left, int uavs) const;
  /// eps_t scaled for a re-plan after a ledger of `spent` against `share`.
  static double Replan(double epsilon, double share, double spent);
  /// Books the flown step, planned at `epsilon`, charged StepCharge. A
  /// step whose start alone spent more than its share (`irreducible`) leaves the next epsilon
  /// where it was: no epsilon would have helped.
  void Spend(const StepRisk& risk, const StepBudget& step, bool irreducible);

 private:
  double remaining_;
  bool spent_once_ = false;
  double last_epsilon_ = 0.0;  // the last step's
  double last_spent_ = 0.0;    // the last step's ledger
};

}  // namespace ecaso::internal
