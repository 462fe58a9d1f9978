// Each of the controller's rules (docs/method.md, "Rules") fires on the case it is for, does
// nothing elsewhere, and is switched off by its switch. Expected values are closed forms.
#include "controller/critical_path.h"
#include "controller/landing_order.h"
#include "controller/pair_requirement.h"
#include "controller/roundabout.h"
#include "controller/rules.h"
#include "controller/sides_unknown.h"
#include "controller/stall_rule.h"
#include "ecaso/controller.h"
#include "step/planners_internal.h"

#include <boost/math/distributions/normal.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ecaso::internal {
namespace {

ControllerSettings QpSettings() {
  ControllerSettings settings;
  settings.epsilon = 0.01;
  settings.planner.method = PlannerMethod::kQp;
  return settings;
}

UavUncertainty Settled(double sigma) { return {sigma, 0.5, false, false}; }

TEST(PairRequirementRules, TheSingleFixRuleRaisesLambdaToTheDirectionFreeDistance) {
  const ControllerSettings settings = QpSettings();
  PairRequirements requirements(settings, ActiveRules(settings));
  UavUncertainty first_fix = Settled(1.0);
  first_fix.single_fix = first_fix.young_filter = true;
  const double sigma_rel = std::sqrt(2.0);
  const PairRequirement settled = requirements.Of(Settled(1.0), Settled(1.0), 10.0);
  EXPECT_EQ(settled.source, RequirementSource::kLambda);
  EXPECT_DOUBLE_EQ(settled.required, settled.lambda);
  const PairRequirement raised = requirements.Of(first_fix, Settled(1.0), 10.0);
  // Rayleigh tail: P(|X| > r) = exp(-r^2 / (2 s^2)) = eps at r = s sqrt(2 ln(1 / eps)).
  EXPECT_NEAR(raised.required, 1.0 + sigma_rel * std::sqrt(2.0 * std::log(100.0)), 1e-12);
  EXPECT_EQ(raised.source, RequirementSource::kSingleFix);
  EXPECT_TRUE(raised.single_fix);

  ControllerSettings off = settings;
  off.planner.rules.single_fix = off.planner.rules.young_filter = false;
  PairRequirements without(off, ActiveRules(off));
  const PairRequirement plain = without.Of(first_fix, Settled(1.0), 10.0);
  EXPECT_EQ(plain.source, RequirementSource::kLambda);
  EXPECT_DOUBLE_EQ(plain.required, settled.required);
}

TEST(PairRequirementRules, TheYoungFilterRuleBoundsTheChordRiskByEpsilon) {
  ControllerSettings settings = QpSettings();
  settings.planner.rules.single_fix = false;
  PairRequirements requirements(settings, ActiveRules(settings));
  // At s = sqrt(2) m lambda is 3.74 m, below the rule's D_th + Phi^-1(1 - eps) s = 4.29 m.
  UavUncertainty young = Settled(1.0);
  young.young_filter = true;
  const PairRequirement raised = requirements.Of(young, Settled(1.0), 10.0);
  const double quantile = boost::math::quantile(boost::math::normal(), 0.99);
  EXPECT_NEAR(raised.required, 1.0 + quantile * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(raised.source, RequirementSource::kYoungFilter);
  EXPECT_GT(raised.required, raised.lambda);

  ControllerSettings nlp = settings;
  nlp.planner.method = PlannerMethod::kNlp;
  PairRequirements not_qp(nlp, ActiveRules(nlp));
  EXPECT_EQ(not_qp.Of(young, Settled(1.0), 10.0).source, RequirementSource::kLambda);
}

TEST(PairRequirementRules, UncertaintyOfCountsFixesFromTheCovariance) {
  // One fix: P = sigma^2; after n fixes of a static UAV P = sigma^2 / n.
  EXPECT_TRUE(UncertaintyOf(Eigen::Matrix2d::Identity() * 4.0, 2.0, 2.0, 0.5).single_fix);
  EXPECT_FALSE(UncertaintyOf(Eigen::Matrix2d::Identity() * 2.0, 2.0, 2.0, 0.5).single_fix);
  EXPECT_TRUE(UncertaintyOf(Eigen::Matrix2d::Identity() * 1.0, 2.0, 2.0, 0.5).young_filter);   // 4 fixes
  EXPECT_FALSE(UncertaintyOf(Eigen::Matrix2d::Identity() * 0.8, 2.0, 2.0, 0.5).young_filter);  // 5 fixes
}

TEST(LandingOrderRule, TheLaterUavHoldsClearOfTheEarlierPad) {
  StepProblem problem;
  problem.tau = 1.0;
  // Pads 1 m apart; A is 10 s out, B 20 s: A lands first, and B must keep 3 + 1 m from A's pad.
  problem.uavs.push_back({Vec2(-50.0, 0.0), Vec2(0.0, 0.0), 5.0});
  problem.uavs.push_back({Vec2(0.0, -99.0), Vec2(0.0, 1.0), 5.0});
  LandingOrder order;
  order.Join();
  order.Join();
  order.SetKey(0, 10.0);
  order.SetKey(1, 20.0);
  const std::vector<int> slot_of{0, 1};
  const auto required = [](int, int, double) { return 3.0; };
  // B is 100 m from A's pad, 20 s at 5 m/s, more than A's 10 s plus a step: not held yet.
  EXPECT_EQ(order.Assign(problem, slot_of, 3.0, 1.0, required), 0);
  problem.uavs[1].position = Vec2(0.0, -30.0);  // now B could come near before A lands
  EXPECT_EQ(order.Assign(problem, slot_of, 3.0, 1.0, required), 1);
  EXPECT_EQ(problem.uavs[0].target, Vec2(0.0, 0.0));
  const Vec2 hold = problem.uavs[1].target;
  EXPECT_GE(hold.norm(), (3.0 + LandingOrder::kHoldMargin) * (1.0 - 1e-12));
  // Straight out from A's pad through B's: (0, 4 (1 + 1e-9)).
  EXPECT_NEAR(hold.x(), 0.0, 1e-12);
  EXPECT_NEAR(hold.y(), 4.0, 1e-6);
}

TEST(StallRuleUnit, FiresAfterFiveStepsWithoutProgressAndTurnsRightFirst) {
  StallRule rule;
  rule.Join();
  StepProblem problem;
  problem.tau = 1.0;
  StepGuidance guidance;
  const std::vector<int> slot_of{0};
  const std::vector<Eigen::Matrix2d> covariance{Eigen::Matrix2d::Identity() * 0.01};
  const std::vector<double> waits_within{3.0};
  int fired_at = -1;
  for (int step = 0; step < 8 && fired_at < 0; ++step) {
    problem.uavs = {{Vec2(0.0, 0.0), Vec2(20.0, 0.0), 5.0}};  // the same spot every step
    guidance.Reset(problem.uavs.size());
    if (rule.Apply(problem, guidance, slot_of, covariance, waits_within) == 1) fired_at = step;
  }
  // Step 0 sets the mark; steps 1 to 5 make five without progress.
  EXPECT_EQ(fired_at, StallRule::kDetourAfterSteps);
  EXPECT_TRUE(guidance.uavs[0].may_retreat);
  EXPECT_DOUBLE_EQ(guidance.uavs[0].turn, -75.0 * M_PI / 180.0);

  // Waiting within its requirement of the pad: it may step back but does not turn.
  StallRule waiting;
  waiting.Join();
  for (int step = 0; step <= StallRule::kDetourAfterSteps; ++step) {
    problem.uavs = {{Vec2(0.0, 0.0), Vec2(2.0, 0.0), 5.0}};
    guidance.Reset(problem.uavs.size());
    waiting.Apply(problem, guidance, slot_of, covariance, waits_within);
  }
  EXPECT_TRUE(guidance.uavs[0].may_retreat);
  EXPECT_EQ(guidance.uavs[0].turn, 0.0);
}

// The stall rule in 3D: progress is the 3D distance (a UAV climbing straight up to a target over
// it gains), and a stalled passer's turn rolls a quarter turn about its line every five steps:
// right, up, left, down.
TEST(StallRuleUnit, In3dFiresOnTheThreeDDistanceAndRollsItsTurnAboutTheLine) {
  StallRule rule;
  rule.Join();
  StepProblem problem;
  problem.tau = 1.0;
  problem.three_d = true;
  StepGuidance guidance;
  const std::vector<int> slot_of{0};
  const std::vector<Eigen::Matrix2d> covariance{Eigen::Matrix2d::Identity() * 0.01};
  const std::vector<double> variance_z{0.0225};
  const std::vector<double> waits_within{4.0};
  PlanningUav uav{Vec2(0.0, 0.0), Vec2(0.0, 0.0), 5.0};
  uav.z = 20.0;
  uav.target_z = 80.0;
  uav.v_max_vertical = 2.0;
  // Climbing 2 m a step over its pad: never stalled, though its horizontal distance is 0.
  for (int step = 0; step < 12; ++step) {
    problem.uavs = {uav};
    problem.uavs[0].z = 20.0 + 2.0 * step;
    guidance.Reset(1);
    EXPECT_EQ(rule.Apply3(problem, guidance, slot_of, covariance, variance_z, waits_within), 0) << step;
  }
  // Held at one spot: stalled after five steps, then rolled by 90 degrees every five.
  StallRule held;
  held.Join();
  std::vector<double> rolls;
  for (int step = 0; step <= 4 * StallRule::kDetourAfterSteps; ++step) {
    problem.uavs = {uav};
    guidance.Reset(1);
    const int marked = held.Apply3(problem, guidance, slot_of, covariance, variance_z, waits_within);
    EXPECT_EQ(marked, step >= StallRule::kDetourAfterSteps ? 1 : 0) << step;
    if (step % StallRule::kDetourAfterSteps == 0 && marked == 1) {
      EXPECT_TRUE(guidance.uavs[0].may_retreat);
      EXPECT_DOUBLE_EQ(guidance.uavs[0].turn, 75.0 * M_PI / 180.0);
      rolls.push_back(guidance.uavs[0].roll);
    }
  }
  // Held, it stays stalled: the roll steps 0, 90, 180, 270 degrees.
  ASSERT_EQ(rolls.size(), 4u);
  for (std::size_t i = 0; i < rolls.size(); ++i) EXPECT_NEAR(rolls[i], static_cast<double>(i) * M_PI / 2.0, 1e-12);
}

// TurnedVelocity3: 75 degrees off the 3D straight line (angle by the dot product), no longer than
// r cos 75 (so the UAV still gains), within the horizontal and climb limits, and for a vertical
// line a level turn at roll 0 and a turn in the vertical plane at roll pi/2.
TEST(StallRuleUnit, TurnedVelocity3IsSeventyFiveDegreesOffTheLineWithinTheLimits) {
  PlanningUav uav{Vec2(0.0, 0.0), Vec2(30.0, 40.0), 5.0};
  uav.z = 50.0;
  uav.target_z = 60.0;
  uav.v_max_vertical = 2.0;
  const double turn = 75.0 * M_PI / 180.0;
  const Eigen::Vector3d line(30.0, 40.0, 10.0);
  for (const double roll : {0.0, M_PI / 2.0, M_PI, 1.5 * M_PI, 0.3}) {
    double vz = 0.0;
    const Vec2 v = TurnedVelocity3(uav, 1.0, turn, roll, vz);
    const Eigen::Vector3d w(v.x(), v.y(), vz);
    EXPECT_NEAR(std::acos(w.normalized().dot(line.normalized())), turn, 1e-9) << roll;
    EXPECT_LE(v.norm(), 5.0 + 1e-12);
    EXPECT_LE(std::abs(vz), 2.0 + 1e-12);
    EXPECT_LE(w.norm(), line.norm() * std::cos(turn) + 1e-12);
    // Still gains on the target.
    EXPECT_LT((line - w).norm(), line.norm()) << roll;
  }
  // Right of a line heading +x is -y at roll 0; up at roll pi/2.
  PlanningUav east{Vec2(0.0, 0.0), Vec2(100.0, 0.0), 5.0};
  east.z = east.target_z = 50.0;
  east.v_max_vertical = 2.0;
  double vz = 0.0;
  EXPECT_LT(TurnedVelocity3(east, 1.0, turn, 0.0, vz).y(), 0.0);
  EXPECT_NEAR(vz, 0.0, 1e-12);
  TurnedVelocity3(east, 1.0, turn, M_PI / 2.0, vz);
  EXPECT_GT(vz, 0.0);
  // A vertical line gets a horizontal component (it has none of its own).
  PlanningUav polar{Vec2(0.0, 0.0), Vec2(0.0, 0.0), 5.0};
  polar.z = 90.0;
  polar.target_z = 10.0;
  polar.v_max_vertical = 2.0;
  EXPECT_GT(TurnedVelocity3(polar, 1.0, turn, 0.0, vz).norm(), 0.0);
  EXPECT_LT(vz, 0.0);
}

TEST(CriticalPathRule, WeighsTheLongestFlightsAndDetectsASymmetricSwap) {
  StepProblem problem;
  problem.tau = 1.0;
  // Flight times 10, 9.5, 3 and 2 s: the first two are within a step of the longest.
  for (const double x : {50.0, 47.5, 15.0, 10.0}) problem.uavs.push_back({Vec2(0.0, x), Vec2(0.0, 0.0), 5.0});
  std::vector<Vec2> own(4, Vec2(0.0, 0.0));
  StepGuidance guidance;
  guidance.Reset(problem.uavs.size());
  const CriticalPath::Verdict verdict = CriticalPath::Apply(problem, guidance, own, 1.0, true);
  EXPECT_EQ(verdict.weighted, 2);
  EXPECT_FALSE(verdict.symmetric_swap);
  EXPECT_EQ(guidance.uavs[0].along_track_weight, CriticalPath::kAlongTrackWeight);
  EXPECT_EQ(guidance.uavs[1].along_track_weight, CriticalPath::kAlongTrackWeight);
  EXPECT_EQ(guidance.uavs[2].along_track_weight, 1.0);

  // Equal flights (a swap): everyone is critical, so nobody is weighted, and it is a swap.
  for (auto& uav : problem.uavs) uav.position = Vec2(0.0, 50.0);
  const CriticalPath::Verdict swap = CriticalPath::Apply(problem, guidance, own, 1.0, true);
  EXPECT_EQ(swap.weighted, 0);
  EXPECT_TRUE(swap.symmetric_swap);
  for (const auto& uav : guidance.uavs) EXPECT_EQ(uav.along_track_weight, 1.0);
}

TEST(SidesUnknownRule, ClosedFormThreshold) {
  const Eigen::Matrix2d one = Eigen::Matrix2d::Identity();
  const double quantile = boost::math::quantile(boost::math::normal(), 0.99);  // 2.326
  // s_est = sqrt(2): unknown below 3.29 m.
  EXPECT_TRUE(SidesUnknown(one, one, 3.28, quantile));
  EXPECT_FALSE(SidesUnknown(one, one, 3.30, quantile));
}

TEST(RoundaboutRule, TurnsOnlyClosingPairs) {
  const double angle = 20.0 * M_PI / 180.0;
  EXPECT_TRUE(RoundaboutTurns(Vec2(10.0, 0.0), Vec2(-2.0, 0.0), angle));   // head-on
  EXPECT_FALSE(RoundaboutTurns(Vec2(10.0, 0.0), Vec2(2.0, 0.0), angle));   // parting
  EXPECT_FALSE(RoundaboutTurns(Vec2(10.0, 0.0), Vec2(-2.0, 0.0), 0.0));    // switched off
  const Vec2 turned = RoundaboutNormal(Vec2(10.0, 0.0), Vec2(-2.0, 0.0), angle);
  EXPECT_NEAR(turned.x(), std::cos(angle), 1e-15);
  EXPECT_NEAR(turned.y(), std::sin(angle), 1e-15);
}

TEST(ActiveRulesTable, QpOnlyRulesAreOffForOtherMethodsAndEverySwitchWorks) {
  ControllerSettings settings = QpSettings();
  const RuleSet qp = ActiveRules(settings);
  for (int r = 0; r < kControllerRuleCount; ++r) EXPECT_TRUE(qp[r]) << AsString(static_cast<ControllerRule>(r));
  settings.planner.method = PlannerMethod::kNlp;
  const RuleSet nlp = ActiveRules(settings);
  for (ControllerRule rule : {ControllerRule::kYoungFilter, ControllerRule::kCriticalPath, ControllerRule::kSwapLookAhead,
                              ControllerRule::kSwapPlan, ControllerRule::kStallRule, ControllerRule::kSidesUnknown})
    EXPECT_FALSE(On(nlp, rule)) << AsString(rule);
  EXPECT_TRUE(On(nlp, ControllerRule::kSingleFix));
  EXPECT_TRUE(On(nlp, ControllerRule::kLandingOrder));
  EXPECT_TRUE(On(nlp, ControllerRule::kRoundabout));

  ControllerSettings off = QpSettings();
  off.arrival_priority = false;
  off.planner.swap_plan = false;
  off.planner.roundabout_deg = 0.0;
  off.planner.rules = {false, false, false, false, false, false, true, false};
  const RuleSet none = ActiveRules(off);
  // The airspace's rules have no switch: an obstacle or a waypoint is always kept; nor has
  // lost_track: a track without fixes is not kept for ever.
  const auto airspace = [](int r) {
    const ControllerRule rule = static_cast<ControllerRule>(r);
    return rule == ControllerRule::kRoute || rule == ControllerRule::kKeepOut || rule == ControllerRule::kEscape ||
           rule == ControllerRule::kLostTrack;
  };
  for (int r = 0; r < kControllerRuleCount; ++r) EXPECT_EQ(none[r], airspace(r)) << AsString(static_cast<ControllerRule>(r));
  off.planner.method = PlannerMethod::kNone;
  const RuleSet straight = ActiveRules(off);
  for (int r = 0; r < kControllerRuleCount; ++r) EXPECT_FALSE(straight[r]) << AsString(static_cast<ControllerRule>(r));
}

// A head-on pair's first step, through the whole controller: both estimates rest on one fix, so
// the single-fix rule sets the pair's requirement (the young-filter bound is lower), the pair
// closes, so the roundabout turns it, and each rule is reported once; with the switches off the
// requirement is lambda.
TEST(ControllerRulesFired, AHeadOnFirstStepReportsItsRules) {
  std::vector<UavSpec> uavs(2);
  uavs[0] = {"A", Vec2(-20.0, 0.0), Vec2(20.0, 0.0), 0.5, 1.0, 5.0, {}, ecaso::OnArrival::kLeave};
  uavs[1] = {"B", Vec2(20.0, 0.0), Vec2(-20.0, 0.0), 0.5, 1.0, 5.0, {}, ecaso::OnArrival::kLeave};
  const std::vector<std::optional<Vec2>> fixes{Vec2(-20.0, 0.0), Vec2(20.0, 0.0)};
  Controller controller(QpSettings(), uavs);
  const StepReport& report = controller.Step(fixes);
  ASSERT_EQ(report.pairs.size(), 1u);
  auto fired = [&](const StepReport& r, ControllerRule rule) { return r.rules_fired[static_cast<std::size_t>(rule)]; };
  EXPECT_EQ(fired(report, ControllerRule::kSingleFix), 1);
  EXPECT_EQ(fired(report, ControllerRule::kRoundabout), 1);
  EXPECT_EQ(fired(report, ControllerRule::kSidesUnknown), 0);  // 40 m apart
  EXPECT_EQ(report.pairs[0].source, RequirementSource::kSingleFix);
  EXPECT_NEAR(report.pairs[0].required, 1.0 + std::sqrt(2.0) * std::sqrt(2.0 * std::log(100.0)), 1e-12);

  ControllerSettings off = QpSettings();
  off.planner.rules.single_fix = off.planner.rules.young_filter = false;
  off.planner.roundabout_deg = 0.0;
  Controller plain(off, uavs);
  const StepReport& plain_report = plain.Step(fixes);
  ASSERT_EQ(plain_report.pairs.size(), 1u);
  EXPECT_EQ(fired(plain_report, ControllerRule::kSingleFix), 0);
  EXPECT_EQ(fired(plain_report, ControllerRule::kRoundabout), 0);
  EXPECT_EQ(plain_report.pairs[0].source, RequirementSource::kLambda);
  EXPECT_DOUBLE_EQ(plain_report.pairs[0].required, plain_report.pairs[0].lambda);
}

}  // namespace
}  // namespace ecaso::internal

namespace ecaso::internal {
namespace {

// Four UAVs on a circle, each bound for its antipode: every flight is as long as the longest, a
// symmetric swap, too small for a swap plan (16), so the rows look further ahead.
TEST(ControllerRulesFired, ASymmetricSwapWithoutAPlanLooksFurtherAhead) {
  std::vector<UavSpec> uavs;
  std::vector<std::optional<Vec2>> fixes;
  for (int k = 0; k < 4; ++k) {
    const Vec2 at(30.0 * std::cos(M_PI * k / 2.0), 30.0 * std::sin(M_PI * k / 2.0));
    uavs.push_back({"U" + std::to_string(k), at, -at, 0.5, 1.0, 5.0, {}, ecaso::OnArrival::kLeave});
    fixes.push_back(at);
  }
  auto look_ahead_fired = [&](const ControllerSettings& settings) {
    Controller controller(settings, uavs);
    return controller.Step(fixes).rules_fired[static_cast<std::size_t>(ControllerRule::kSwapLookAhead)];
  };
  ControllerSettings settings;
  settings.planner.method = PlannerMethod::kQp;
  EXPECT_EQ(look_ahead_fired(settings), 1);
  settings.planner.rules.swap_look_ahead = false;
  EXPECT_EQ(look_ahead_fired(settings), 0);
  // Not a swap: two of the four flights are 5 s, the others 12 s.
  settings.planner.rules.swap_look_ahead = true;
  uavs[0].target = Vec2(5.0, 0.0);
  uavs[1].target = Vec2(0.0, 5.0);
  EXPECT_EQ(look_ahead_fired(settings), 0);
}

}  // namespace
}  // namespace ecaso::internal
