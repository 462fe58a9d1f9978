// qp in three dimensions: whole-step separation by the exact 3D probability, the floor and
// ceiling, a head-on pair that climbs instead of turning, a random 3D fleet, and the settings
// refused in 3D. Expected values are the quadrature (independent of the planner's ball), the
// band itself, the 2D twin's flight, or the world's continuous-time 3D closest approach.
#include "test_support.h"
#include "chance/chance3d.h"
#include "ecaso/controller.h"
#include "ecaso/mission.h"
#include "ecaso/planner.h"
#include "ecaso/validation.h"
#include "json_codec.h"
#include "step/planners_internal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace {

using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;

bool HasErrorAt(const std::vector<ecaso::FieldError>& errors, const std::string& path, const std::string& part) {
  return std::any_of(errors.begin(), errors.end(), [&](const ecaso::FieldError& e) {
    return e.path == path && e.message.find(part) != std::string::npos;
  });
}

UavSpec Uav3(const std::string& id, Vec2 start, double start_z, Vec2 target, double target_z) {
  return ecaso::test::Uav3(id, start, start_z, target, target_z, 1.5);
}

Scenario Scenario3(std::vector<UavSpec> uavs, double floor = 0.0, double ceiling = 100.0) {
  Scenario s;
  s.dimensions = 3;
  s.altitude = ecaso::AltitudeBand{floor, ceiling};
  s.uavs = std::move(uavs);
  return s;
}

// Horizontal length of a flown path, m, completed to the target (arrival stops it within the
// tolerance, which would otherwise count as distance saved).
double HorizontalLength(const ecaso::Trajectory& t, const Vec2& target) {
  double length = (t.true_pos.back() - target).norm();
  for (std::size_t i = 1; i < t.true_pos.size(); ++i) length += (t.true_pos[i] - t.true_pos[i - 1]).norm();
  return length;
}

TEST(Qp3d, WholeStepSeparationOnRandom3dCrowds) {
  const double eps = 0.01, radius = 0.5, tau = 1.0;
  const ecaso::RelativeSigma3 sigma{std::sqrt(2.0), 1.5 * std::sqrt(2.0)};
  const double d_th = 2.0 * radius;
  const double required = ecaso::SphereSafetyDistanceAllDirections(eps, sigma, d_th).safety.distance;
  // Beyond this distance the chord cannot touch: collision needs |e| >= distance - D_th, and
  // P(|e| > 12 s_v) < 1e-30 for a Gaussian of per-axis sigmas at most s_v.
  const double far = d_th + 12.0 * sigma.vertical;
  ecaso::PlannerSettings settings;
  std::unique_ptr<ecaso::StepPlanner> planner = ecaso::MakeStepPlanner(settings);
  std::mt19937_64 rng(3232);
  std::uniform_int_distribution<int> count(8, 20);
  int moved = 0, crowds = 0;
  for (int crowd = 0; crowd < 6; ++crowd) {
    const int k = count(rng);
    const double side = 6.0 * std::sqrt(static_cast<double>(k));
    std::uniform_real_distribution<double> place(0.0, side), height(20.0, 20.0 + side / 2.0);
    std::uniform_real_distribution<double> far_place(-60.0, 60.0 + side), far_height(5.0, 95.0);
    ecaso::StepProblem problem;
    problem.tau = tau;
    problem.three_d = true;
    problem.altitude = ecaso::AltitudeBand{0.0, 100.0};
    std::vector<Eigen::Vector3d> at;
    while (static_cast<int>(problem.uavs.size()) < k) {
      const Eigen::Vector3d p(place(rng), place(rng), height(rng));
      // Starts outside every ball: the chord argument is the outside pairs' (inside ones only
      // may not close).
      if (std::any_of(at.begin(), at.end(), [&](const Eigen::Vector3d& q) { return (p - q).norm() < required + 0.05; })) continue;
      at.push_back(p);
      ecaso::PlanningUav u;
      u.position = Vec2(p.x(), p.y());
      u.z = p.z();
      u.target = Vec2(far_place(rng), far_place(rng));
      u.target_z = far_height(rng);
      u.v_max = 5.0;
      u.v_max_vertical = 2.0;
      u.sigma_vertical = 1.5;
      problem.uavs.push_back(u);
    }
    for (int a = 0; a < k; ++a)
      for (int b = a + 1; b < k; ++b) problem.pairs.push_back({a, b, required, required, sigma.horizontal, Vec2::UnitX()});
    const ecaso::StepSolution solution = planner->Solve(problem, ecaso::SolveBudget{60.0});
    ASSERT_EQ(solution.velocities.size(), problem.uavs.size());
    ASSERT_EQ(solution.velocities_z.size(), problem.uavs.size());
    ++crowds;
    double change = 0.0;
    for (int i = 0; i < k; ++i) {
      double straight_z = 0.0;
      const Vec2 straight = ecaso::internal::GreedyVelocity3(problem.uavs[i], tau, straight_z);
      change = std::max(change, std::hypot((solution.velocities[i] - straight).norm(), solution.velocities_z[i] - straight_z));
      // The climb limit and the speed limit, exactly.
      EXPECT_LE(std::abs(solution.velocities_z[i]), 2.0);
      EXPECT_LE(solution.velocities[i].norm(), 5.0 * (1.0 + 1e-12));
    }
    if (change > 0.1) ++moved;
    for (const ecaso::PairConstraint& pair : problem.pairs) {
      const Eigen::Vector3d d = at[pair.a] - at[pair.b];
      const Eigen::Vector3d w(solution.velocities[pair.a].x() - solution.velocities[pair.b].x(),
                              solution.velocities[pair.a].y() - solution.velocities[pair.b].y(),
                              solution.velocities_z[pair.a] - solution.velocities_z[pair.b]);
      if ((d + w * std::clamp(-d.dot(w) / std::max(w.squaredNorm(), 1e-300), 0.0, tau)).norm() > far) continue;
      for (int s = 0; s <= 199; ++s) {
        const Eigen::Vector3d mu = d + w * (tau * s / 199.0);
        const double risk = ecaso::SphereCollisionProbability(std::hypot(mu.x(), mu.y()), mu.z(), sigma, d_th);
        ASSERT_LE(risk, eps * (1.0 + 1e-6)) << "crowd " << crowd << " pair " << pair.a << "," << pair.b << " t " << s;
      }
    }
  }
  // Not a hover: most crowds had to change some UAV's straight velocity.
  EXPECT_GE(moved, crowds / 2) << moved << " of " << crowds;
}

TEST(Qp3d, FloorAndCeilingHoldOverAMission) {
  // Head-on pairs flying just above the floor and just under the ceiling of a 10 m band: each
  // would part vertically, which for the lower (upper) one means through the floor (ceiling).
  std::vector<UavSpec> uavs;
  for (int k = 0; k < 3; ++k) {
    const double y = 30.0 * k;
    uavs.push_back(Uav3("lo" + std::to_string(k) + "a", Vec2(0.0, y), 20.5, Vec2(80.0, y), 20.5));
    uavs.push_back(Uav3("lo" + std::to_string(k) + "b", Vec2(80.0, y + 0.3), 21.0, Vec2(0.0, y + 0.3), 21.0));
    uavs.push_back(Uav3("hi" + std::to_string(k) + "a", Vec2(0.0, y + 15.0), 29.0, Vec2(80.0, y + 15.0), 29.0));
    uavs.push_back(Uav3("hi" + std::to_string(k) + "b", Vec2(80.0, y + 15.3), 29.5, Vec2(0.0, y + 15.3), 29.5));
  }
  Scenario s = Scenario3(uavs, 20.0, 30.0);
  s.seed = 11;
  ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
  const ecaso::MissionResult r = ecaso::RunMission(s);
  EXPECT_EQ(r.status, ecaso::MissionStatus::kCompleted);
  EXPECT_EQ(r.metrics.collisions, 0);
  int checked = 0;
  for (const ecaso::Trajectory& t : r.trajectories) {
    ASSERT_EQ(t.estimate_z.size(), t.velocity_z.size());
    for (std::size_t i = 0; i < t.velocity_z.size(); ++i) {
      // The planned end, from the estimate the plan was made at, stays in the band (or, for an
      // estimate the noise put outside it, comes no farther out).
      const double end = t.estimate_z[i] + t.velocity_z[i] * s.tau;
      EXPECT_GE(end, std::min(20.0, t.estimate_z[i])) << t.id << " step " << i;
      EXPECT_LE(end, std::max(30.0, t.estimate_z[i])) << t.id << " step " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(Qp3d, HeadOnLevelPairClimbsAndDetoursLessThanIn2d) {
  UavSpec a = Uav3("a", Vec2(0.0, 0.0), 50.0, Vec2(100.0, 0.0), 50.0);
  UavSpec b = Uav3("b", Vec2(100.0, 0.0), 50.0, Vec2(0.0, 0.0), 50.0);
  // Fixes good to 5 cm: the pass is the planner's choice, not the noise's.
  for (UavSpec* u : {&a, &b}) u->sigma = 0.05, u->sigma_vertical = 0.075;
  double detour3 = 0.0, detour2 = 0.0, lateral3 = 0.0, lateral2 = 0.0, climb = 0.0, wander = 0.0, lateral0 = 0.0;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    Scenario three = Scenario3({a, b});
    three.seed = seed;
    Scenario flat = three;
    flat.dimensions = 2;
    flat.altitude.reset();
    for (UavSpec& u : flat.uavs) u.sigma_vertical.reset();
    ASSERT_TRUE(ecaso::Validate(three).empty());
    ASSERT_TRUE(ecaso::Validate(flat).empty());
    const ecaso::MissionResult r3 = ecaso::RunMission(three);
    const ecaso::MissionResult r2 = ecaso::RunMission(flat);
    // The same flight without avoidance: how far the estimates' noise alone moves it.
    Scenario straight = three;
    straight.planner.method = ecaso::PlannerMethod::kNone;
    const ecaso::MissionResult r0 = ecaso::RunMission(straight);
    for (const ecaso::Trajectory& t : r0.trajectories) {
      for (double z : t.true_z) wander = std::max(wander, std::abs(z - 50.0));
      for (const Vec2& p : t.true_pos) lateral0 = std::max(lateral0, std::abs(p.y()));
    }
    ASSERT_EQ(r3.status, ecaso::MissionStatus::kCompleted) << seed;
    ASSERT_EQ(r2.status, ecaso::MissionStatus::kCompleted) << seed;
    EXPECT_EQ(r3.metrics.collisions, 0);
    for (std::size_t k = 0; k < 2; ++k) {
      detour3 += HorizontalLength(r3.trajectories[k], three.uavs[k].target) - 100.0;
      detour2 += HorizontalLength(r2.trajectories[k], flat.uavs[k].target) - 100.0;
      for (const Vec2& p : r3.trajectories[k].true_pos) lateral3 = std::max(lateral3, std::abs(p.y()));
      for (const Vec2& p : r2.trajectories[k].true_pos) lateral2 = std::max(lateral2, std::abs(p.y()));
      for (double z : r3.trajectories[k].true_z) climb = std::max(climb, std::abs(z - 50.0));
    }
  }
  // The pair parted vertically, far more than its fixes' noise moves the straight flight ...
  EXPECT_GT(climb, 10.0 * wander);
  // ... and flew less far in the plane, and less far off its line, than the 2D pair that turned.
  EXPECT_LT(detour3, detour2);
  EXPECT_LT(lateral3, lateral2);
}

TEST(Qp3d, RandomFleetFliesWithoutCollisions) {
  for (const int k : {16, 32}) {
    std::mt19937_64 rng(900 + k);
    const double side = 20.0 * std::sqrt(static_cast<double>(k));
    std::uniform_real_distribution<double> place(0.0, side), height(10.0, 90.0);
    std::vector<UavSpec> uavs;
    std::vector<Eigen::Vector3d> starts, targets;
    auto spaced = [](const std::vector<Eigen::Vector3d>& set, const Eigen::Vector3d& p) {
      return std::none_of(set.begin(), set.end(), [&](const Eigen::Vector3d& q) { return (p - q).norm() < 8.0; });
    };
    while (static_cast<int>(uavs.size()) < k) {
      const Eigen::Vector3d s(place(rng), place(rng), height(rng)), t(place(rng), place(rng), height(rng));
      if (!spaced(starts, s) || !spaced(targets, t)) continue;
      starts.push_back(s);
      targets.push_back(t);
      uavs.push_back(Uav3("u" + std::to_string(uavs.size()), Vec2(s.x(), s.y()), s.z(), Vec2(t.x(), t.y()), t.z()));
    }
    Scenario s = Scenario3(uavs);
    s.seed = static_cast<std::uint64_t>(k);
    ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
    const ecaso::MissionResult r = ecaso::RunMission(s);
    EXPECT_EQ(r.status, ecaso::MissionStatus::kCompleted) << k;
    EXPECT_EQ(r.metrics.collisions, 0) << k;
    int arrived = 0;
    for (const ecaso::UavOutcome& u : r.uavs) arrived += u.arrived;
    EXPECT_EQ(arrived, k);
  }
}

// Sides unknown in 3D (docs/method.md, "qp in 3D"): two level UAVs 3.16 m apart whose first fixes
// put them 0.87 m apart the wrong way round, then exact ones. Parted along the estimated offset
// they fly through each other; moving as one until the fixes settle the side, the true chords
// (closed form of the linear 3D relative motion over each step) stay clear of D_th = 1 m, the
// pair drifts at most kAsOneDrift per axis in the first step, and both land.
double LeastOverStep(const Eigen::Vector3d& d, const Eigen::Vector3d& w, double tau) {
  const double speed2 = w.squaredNorm();
  const double t = speed2 > 0.0 ? std::clamp(-d.dot(w) / speed2, 0.0, tau) : 0.0;
  return (d + w * t).norm();
}

double LeastDistanceAfterWrongWayFirstFixes(bool sides_unknown) {
  Scenario s = Scenario3({Uav3("A", Vec2(0.0, 0.0), 50.0, Vec2(-40.0, 150.0), 50.0),
                          Uav3("B", Vec2(0.0, 3.16), 50.0, Vec2(-40.0, -150.0), 50.0)});
  s.max_steps = 80;
  s.planner.rules.sides_unknown = sides_unknown;
  EXPECT_TRUE(ecaso::Validate(s).empty());
  ecaso::Controller controller(ecaso::ControllerSettingsOf(s), s.uavs);
  std::vector<Eigen::Vector3d> truth = {{0.0, 0.0, 50.0}, {0.0, 3.16, 50.0}};
  double least = INFINITY;
  for (int step = 0; step < s.max_steps && !controller.AllArrived(); ++step) {
    std::vector<std::optional<Vec2>> fixes(2);
    std::vector<std::optional<double>> fixes_z(2);
    for (int k = 0; k < 2; ++k)
      if (controller.uavs()[k].active) fixes[k] = Vec2(truth[k].x(), truth[k].y()), fixes_z[k] = truth[k].z();
    if (step == 0) fixes = {Vec2(0.0, 0.87), Vec2(0.0, 0.0)};
    const ecaso::StepReport& report = controller.Step(ecaso::StepInput{fixes, fixes_z});
    std::vector<Eigen::Vector3d> velocity(2, Eigen::Vector3d::Zero());
    for (const ecaso::UavCommand& c : report.commands) velocity[c.slot] = {c.velocity.x(), c.velocity.y(), c.velocity_z};
    if (report.commands.size() == 2) {
      least = std::min(least, LeastOverStep(truth[0] - truth[1], velocity[0] - velocity[1], s.tau));
      if (step == 0 && sides_unknown) {
        EXPECT_LE(((velocity[0] - velocity[1]) * s.tau).cwiseAbs().maxCoeff(), ecaso::internal::kAsOneDrift + 1e-9);
      }
    }
    for (int k = 0; k < 2; ++k) truth[k] += velocity[k] * s.tau;
  }
  if (sides_unknown) {
    EXPECT_TRUE(controller.AllArrived());
  }
  return least;
}

TEST(Qp3d, FirstFixesTheWrongWayRoundDoNotDriveAPairThroughItself) {
  EXPECT_GT(LeastDistanceAfterWrongWayFirstFixes(true), 1.0);
  // The rule is what keeps them apart: without it the pair closes to contact.
  EXPECT_LT(LeastDistanceAfterWrongWayFirstFixes(false), 1.0);
}

TEST(Qp3d, SettingsQpCannotCarryTo3dAreRefusedNamingTheField) {
  Scenario s = Scenario3({Uav3("a", Vec2(0.0, 0.0), 10.0, Vec2(50.0, 0.0), 20.0), Uav3("b", Vec2(0.0, 10.0), 10.0, Vec2(50.0, 10.0), 20.0)});
  ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;  // qp flies 3D
  s.uavs[1].waypoints.push_back({Vec2(25.0, 10.0), 1.0});
  s.uavs[1].waypoints.back().z = 15.0;
  s.planner.rules.no_closing_rows = false;
  std::vector<ecaso::FieldError> errors = ecaso::Validate(s);
  EXPECT_TRUE(HasErrorAt(errors, "uavs[1].waypoints", "is not available in 3D yet"));
  EXPECT_TRUE(HasErrorAt(errors, "planner.rules.no_closing_rows", "is not available in 3D yet"));
  s.uavs[1].waypoints.clear();
  s.planner.rules.no_closing_rows = true;
  s.planner.method = ecaso::PlannerMethod::kNone;
  s.uavs[1].waypoints.push_back({Vec2(25.0, 10.0), 1.0});
  EXPECT_TRUE(ecaso::Validate(s).empty());  // none flies waypoints in 3D
  // The same refusal through the JSON reader (the HTTP and CLI entry).
  const ecaso::json::ScenarioParse parse = ecaso::json::ParseScenarioText(R"({"altitude": {"min": 0, "max": 100}, "uavs": [
    {"id": "a", "start": [0, 0, 10], "target": [50, 0, 20], "waypoints": [{"position": [25, 0, 15]}]}]})");
  EXPECT_FALSE(parse.scenario.has_value());
  EXPECT_TRUE(HasErrorAt(parse.errors, "uavs[0].waypoints", "is not available in 3D yet"));
}

}  // namespace
