// The controller's state and its step, behind ecaso::Controller: the filters, the rules
// (docs/method.md, "Rules") and the planner, with every workspace reused from step to step.
#pragma once

#include "controller/intruder_rule.h"
#include "controller/keep_out_rule.h"
#include "controller/landing_order.h"
#include "controller/pair_requirement.h"
#include "controller/risk_budget.h"
#include "controller/risk_ledger.h"
#include "controller/route_rule.h"
#include "controller/rules.h"
#include "controller/stall_rule.h"
#include "controller/swap_plan_rule.h"
#include "ecaso/controller.h"
#include "step/planners_internal.h"
#include "step/spatial_grid.h"

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <vector>

namespace ecaso::internal {

class ControllerCore {
 public:
  using Clock = std::chrono::steady_clock;

  ControllerCore(const ControllerSettings& settings, const std::vector<UavSpec>& uavs);

  const StepReport& Step(const std::vector<std::optional<Vec2>>& fixes,
                         const std::vector<std::optional<Vec2>>* velocities = nullptr,
                         const RecordedStep* recorded = nullptr,
                         const std::vector<std::optional<double>>* fixes_z = nullptr);
  void Drop(int slot);
  void Join(const UavSpec& spec);
  void Leave(int slot);
  void Retarget(int slot, const Vec2& target, std::optional<double> target_z = std::nullopt);
  void SetObstacles(const std::vector<Obstacle>& obstacles);

  const std::vector<ControlledUav>& uavs() const { return uavs_; }
  const ControllerSettings& settings() const { return settings_; }
  int steps_taken() const { return steps_taken_; }

 private:
  void Filter(const std::vector<std::optional<Vec2>>& fixes, const std::vector<std::optional<Vec2>>* velocities,
              const std::vector<std::optional<double>>* fixes_z);
  void ApplyIntruderRule();
  void BuildProblem();
  void LambdaRange();
  void ApplyUavRules();
  void ApplyAirspaceRules();
  void UpdateAirspace();
  void BuildPairs();
  void BuildPairs3();
  void ApplyAirspaceRules3();
  /// The obstacles the keep-out rows and the ledger see: in 3D every prism (routes_ then holds
  /// only the routed ones), in 2D the route rule's map.
  const ObstacleMap& KeepOutMap() const { return three_d() ? prisms_ : routes_.map(); }
  void Command();
  void GuardVelocities(const StepSolution& solution);
  void Account();
  void CommandVertical(const StepSolution& solution);
  bool three_d() const { return settings_.dimensions == 3; }
  void SetStepEpsilon(double epsilon);
  double StepsLeft() const;
  void PlanAgain();
  void KeepBudget(Clock::time_point solve_began);
  double SolveSeconds(double left, int replan) const;
  BudgetShortfall Shortfall() const;
  double HoverFloor();
  void Fired(ControllerRule rule, int count) { report_.rules_fired[static_cast<std::size_t>(rule)] += count; }
  PairRequirement Requirement(int slot_a, int slot_b, double estimated_distance) {
    return requirements_.Of(uncertainty_[static_cast<std::size_t>(slot_a)], uncertainty_[static_cast<std::size_t>(slot_b)],
                            estimated_distance);
  }

  ControllerSettings settings_;
  RuleSet rules_;
  PairRequirements requirements_;
  std::unique_ptr<GuidedStepPlanner> planner_;
  std::vector<ControlledUav> uavs_;
  std::vector<UavUncertainty> uncertainty_;  // per slot, this step's
  LandingOrder landing_order_;
  StallRule stall_rule_;
  SwapPlanRule swap_plan_;
  RouteRule routes_;
  KeepOutRule keep_out_;
  ObstacleMap prisms_;  // 3D: every obstacle, as a prism
  bool airspace_ = false;  // obstacles, or a UAV with waypoints: the airspace's rules run
  int steps_taken_ = 0;
  double swap_plan_search_ms_ = 0.0;  // wall clock of this step's search, ms (0 on other steps)
  bool swap_plan_cut_ = false;        // this step's search ran out of wall clock
  std::optional<RiskBudget> budget_;  // with a mission budget
  double step_epsilon_ = 0.0;           // this step's pair and track epsilon: settings_.epsilon, or the budget's
  double step_obstacle_epsilon_ = 0.0;  // this step's obstacle epsilon
  std::array<int, kControllerRuleCount> fired_before_pairs_{};  // for a re-plan's counts
  bool floor_over_share_ = false;  // this step's start alone spends more than its share
  const RecordedStep* recorded_ = nullptr;  // a replayed step's clock facts, in place of the clock
  std::optional<std::chrono::steady_clock::time_point> step_deadline_;  // this step's, when the settings have one

  // Workspaces reused every step.
  StepProblem problem_;
  StepGuidance guidance_;  // what the rules add to problem_
  StepReport report_;
  std::vector<int> slot_of_;          // problem index -> slot
  std::vector<Vec2> own_targets_;     // problem index -> its own target (not a hold point)
  std::vector<double> bounds_;        // problem index -> upper bound of its pairs' requirements, m
  std::vector<Eigen::Matrix2d> covariances_;  // problem index -> estimate's position covariance
  std::vector<double> variances_z_;           // 3D: problem index -> altitude estimate's variance
  std::vector<Vec2> positions_;
  std::vector<IndexPair> candidates_;
  std::vector<PairRequirement> pair_requirements_;  // per problem pair
  std::vector<Vec2> velocities_;
  std::vector<char> escaping_;  // problem index -> leaving a keep-out region this step
  UniformGrid grid_;
  RiskLedger ledger_;
  std::vector<LedgerUav> ledger_uavs_;
  std::vector<LedgerTrack> ledger_tracks_;
  std::vector<double> ledger_shares_;
  std::map<std::pair<double, double>, int> classes_;  // (sigma, radius) classes of the lambda range
  double largest_radius_ = 0.0;  // m, over this step's active UAVs
  double largest_sigma_ = 0.0;   // m
};

}  // namespace ecaso::internal
