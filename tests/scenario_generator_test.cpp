// Generated fleets: every constraint of random-K, circle-K and sphere-K checked by brute force,
// and the same settings giving the same scenario.
#include "ecaso/mission.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/validation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

namespace {

using ecaso::GeneratedLayout;
using ecaso::GeneratorSettings;
using ecaso::Scenario;
using ecaso::Vec2;

Scenario Make(GeneratedLayout layout, int uavs, std::uint64_t seed = 1) {
  GeneratorSettings settings;
  settings.layout = layout;
  settings.uavs = uavs;
  settings.seed = seed;
  if (layout == GeneratedLayout::kSphere) settings.dimensions = 3;
  const ecaso::GeneratedScenario generated = ecaso::GenerateScenario(settings);
  EXPECT_TRUE(generated.scenario) << generated.error;
  return *generated.scenario;
}

void ExpectScenarioDefaults(const Scenario& s) {
  EXPECT_EQ(s.epsilon, 0.01);
  EXPECT_EQ(s.tau, 1.0);
  for (const auto& u : s.uavs) {
    ASSERT_EQ(u.sigma, 1.0);
    ASSERT_EQ(u.radius, 0.5);
    ASSERT_EQ(u.v_max, 5.0);
  }
  EXPECT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
}

double LeastPairDistance(const std::vector<Vec2>& points) {
  double least = INFINITY;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j) least = std::min(least, (points[i] - points[j]).norm());
  return least;
}

class RandomLayout : public ::testing::TestWithParam<std::pair<int, std::uint64_t>> {};

TEST_P(RandomLayout, MeetsEveryConstraintByBruteForce) {
  const auto [k, seed] = GetParam();
  const Scenario s = Make(GeneratedLayout::kRandom, k, seed);
  ASSERT_EQ(static_cast<int>(s.uavs.size()), k);
  ExpectScenarioDefaults(s);
  const double side = 20.0 * std::sqrt(static_cast<double>(k));
  std::vector<Vec2> starts, targets;
  std::set<std::string> ids;
  for (const auto& u : s.uavs) {
    for (const Vec2& p : {u.start, u.target}) {
      ASSERT_GE(p.minCoeff(), 0.0);
      ASSERT_LE(p.maxCoeff(), side);
    }
    ASSERT_GE((u.target - u.start).norm(), side / 3.0) << u.id;
    starts.push_back(u.start);
    targets.push_back(u.target);
    ids.insert(u.id);
  }
  EXPECT_EQ(static_cast<int>(ids.size()), k);
  if (k > 1) {
    EXPECT_GE(LeastPairDistance(starts), 3.0);
    EXPECT_GE(LeastPairDistance(targets), 3.0);
  }
  ASSERT_TRUE(s.area);
  EXPECT_EQ(s.area->max, Vec2(side, side));
}

INSTANTIATE_TEST_SUITE_P(Seeded, RandomLayout,
                         ::testing::Values(std::pair{1, 1ULL}, std::pair{2, 7ULL}, std::pair{8, 1ULL}, std::pair{8, 2ULL},
                                           std::pair{64, 3ULL}, std::pair{256, 4ULL}, std::pair{1000, 5ULL},
                                           std::pair{10000, 6ULL}));

// Mean and variance of one coordinate, in units of the side.
std::pair<double, double> Moments(const std::vector<double>& xs) {
  double sum = 0.0, sum2 = 0.0;
  for (double x : xs) {
    sum += x;
    sum2 += x * x;
  }
  const double n = static_cast<double>(xs.size());
  const double mean = sum / n;
  return {mean, sum2 / n - mean * mean};
}

// Rejection keeps the starts close to uniform at this density: the mean and variance of each
// coordinate over 4,000 starts match U(0, side) within 4 standard errors. The targets are
// uniform CONDITIONED on |T - S| >= side / 3, which pushes them outwards: their variance is
// checked against a separate Monte Carlo of that definition (no spacing rule, other RNG).
TEST(RandomLayoutLaw, StartsAreUniformAndTargetsFollowTheDistanceRule) {
  const int k = 4000;
  const Scenario s = Make(GeneratedLayout::kRandom, k, 9);
  const double side = 20.0 * std::sqrt(static_cast<double>(k));
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> reference;
  while (reference.size() < 200000) {
    const Vec2 start(u(rng), u(rng)), target(u(rng), u(rng));
    if ((target - start).norm() >= 1.0 / 3.0) reference.push_back(target.x());
  }
  const auto [reference_mean, reference_variance] = Moments(reference);
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<double> starts, targets;
    for (const auto& uav : s.uavs) {
      starts.push_back(uav.start[axis] / side);
      targets.push_back(uav.target[axis] / side);
    }
    const auto [start_mean, start_variance] = Moments(starts);
    EXPECT_NEAR(start_mean, 0.5, 4.0 * std::sqrt(1.0 / 12.0 / k));
    EXPECT_NEAR(start_variance, 1.0 / 12.0, 4.0 * std::sqrt(1.0 / 180.0 / k));  // Var of (x - 1/2)^2 is 1/180
    const auto [target_mean, target_variance] = Moments(targets);
    EXPECT_NEAR(target_mean, reference_mean, 4.0 * std::sqrt(reference_variance / k));
    EXPECT_NEAR(target_variance, reference_variance, 4.0 * std::sqrt(1.0 / 180.0 / k));
  }
  EXPECT_GT(reference_variance, 1.0 / 12.0 + 0.003);  // the rule is visible: not plain uniform
}

TEST(RandomLayoutLaw, SameSeedSameScenarioOtherSeedOtherScenario) {
  const Scenario a = Make(GeneratedLayout::kRandom, 200, 42);
  const Scenario b = Make(GeneratedLayout::kRandom, 200, 42);
  const Scenario c = Make(GeneratedLayout::kRandom, 200, 43);
  int differing = 0;
  for (std::size_t i = 0; i < a.uavs.size(); ++i) {
    ASSERT_EQ(a.uavs[i].start, b.uavs[i].start);
    ASSERT_EQ(a.uavs[i].target, b.uavs[i].target);
    differing += a.uavs[i].start != c.uavs[i].start;
  }
  EXPECT_EQ(differing, 200);
  EXPECT_EQ(a.seed, 42u);
  EXPECT_EQ(a.name, "random-200-seed-42");
}

class CircleLayout : public ::testing::TestWithParam<int> {};

TEST_P(CircleLayout, EvenlySpacedOnTheRingBoundForTheAntipode) {
  const int k = GetParam();
  const Scenario s = Make(GeneratedLayout::kCircle, k);
  ASSERT_EQ(static_cast<int>(s.uavs.size()), k);
  ExpectScenarioDefaults(s);
  const double radius = 5.0 * k / (2.0 * M_PI) + 20.0;
  for (int i = 0; i < k; ++i) {
    const auto& u = s.uavs[static_cast<std::size_t>(i)];
    ASSERT_NEAR(u.start.norm(), radius, 1e-9 * radius);
    ASSERT_EQ(u.target, Vec2(-u.start));
    // Neighbours on the ring are a chord 2 R sin(pi / K) apart.
    const auto& next = s.uavs[static_cast<std::size_t>((i + 1) % k)];
    if (k > 1) {
      ASSERT_NEAR((next.start - u.start).norm(), 2.0 * radius * std::sin(M_PI / k), 1e-9 * radius);
    }
  }
  EXPECT_EQ(s.name, "circle-" + std::to_string(k));
}

INSTANTIATE_TEST_SUITE_P(Sizes, CircleLayout, ::testing::Values(1, 2, 16, 64, 256));

// The sphere-K layout in the frame of its centre: each UAV's start and target as 3D points.
struct SpherePoints {
  std::vector<Eigen::Vector3d> starts, targets;
};

SpherePoints CentredPoints(const Scenario& s, double radius) {
  const Eigen::Vector3d centre(0.0, 0.0, radius + 10.0);
  SpherePoints points;
  for (const auto& u : s.uavs) {
    points.starts.push_back(Eigen::Vector3d(u.start.x(), u.start.y(), u.start_z) - centre);
    points.targets.push_back(Eigen::Vector3d(u.target.x(), u.target.y(), u.target_z) - centre);
  }
  return points;
}

double LeastPairDistance3(const std::vector<Eigen::Vector3d>& points) {
  double least = INFINITY;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j) least = std::min(least, (points[i] - points[j]).norm());
  return least;
}

class SphereLayout : public ::testing::TestWithParam<int> {};

// Every UAV on the sphere of radius 3.5 sqrt(K) about (0, 0, R + 10), bound for its antipode,
// inside a band that holds the sphere with 10 m to spare; neighbours (brute force over all
// pairs) at least the 9.3 m the header promises, and about 3.09 R / sqrt(K), the Fibonacci
// lattice's spacing, from 24 UAVs on; the points spread evenly: each octant holds K / 8 of them.
TEST_P(SphereLayout, EvenlyOnTheSphereBoundForTheAntipode) {
  const int k = GetParam();
  const Scenario s = Make(GeneratedLayout::kSphere, k);
  ASSERT_EQ(static_cast<int>(s.uavs.size()), k);
  ExpectScenarioDefaults(s);
  const double radius = 3.5 * std::sqrt(static_cast<double>(k));
  EXPECT_EQ(s.dimensions, 3);
  ASSERT_TRUE(s.altitude);
  EXPECT_EQ(s.altitude->min, 0.0);
  EXPECT_NEAR(s.altitude->max, 2.0 * radius + 20.0, 1e-9 * radius);
  const SpherePoints points = CentredPoints(s, radius);
  std::array<int, 8> octants{};
  for (std::size_t i = 0; i < s.uavs.size(); ++i) {
    ASSERT_FALSE(s.uavs[i].sigma_vertical) << "the default 1.5 sigma";
    ASSERT_NEAR(points.starts[i].norm(), radius, 1e-9 * radius) << i;
    ASSERT_NEAR((points.targets[i] + points.starts[i]).norm(), 0.0, 1e-9 * radius) << i;
    const Eigen::Vector3d& p = points.starts[i];
    ++octants[static_cast<std::size_t>((p.x() > 0) + 2 * (p.y() > 0) + 4 * (p.z() > 0))];
  }
  if (k >= 2) {
    const double least = LeastPairDistance3(points.starts);
    EXPECT_GE(least, 9.3) << k;
    // The antipode map is an isometry: targets are spaced as the starts are.
    EXPECT_NEAR(LeastPairDistance3(points.targets), least, 1e-9 * radius);
    if (k >= 24) {
      EXPECT_NEAR(least, 3.09 * radius / std::sqrt(static_cast<double>(k)), 0.01 * least) << k;
    }
  }
  if (k >= 512) {
    for (const int count : octants) EXPECT_NEAR(count, k / 8.0, 0.05 * k / 8.0);
  }
  EXPECT_EQ(s.name, "sphere-" + std::to_string(k));
}

INSTANTIATE_TEST_SUITE_P(Sizes, SphereLayout, ::testing::Values(1, 2, 3, 24, 100, 812));

// --radius: the least admissible radius keeps neighbours 3 m apart (brute force), 1 % less is
// refused, and the setting is the sphere's alone.
TEST(Generator, SphereRadiusIsChecked) {
  GeneratorSettings settings;
  settings.layout = GeneratedLayout::kSphere;
  settings.dimensions = 3;
  settings.uavs = 200;
  const double least = ecaso::SphereLeastRadius(settings.uavs);
  settings.radius = least;
  const auto at_least = ecaso::GenerateScenario(settings);
  ASSERT_TRUE(at_least.scenario) << at_least.error;
  const double spacing = LeastPairDistance3(CentredPoints(*at_least.scenario, least).starts);
  EXPECT_GE(spacing, 3.0 - 1e-9);
  EXPECT_LT(spacing, 3.0 + 1e-6);
  EXPECT_TRUE(ecaso::Validate(*at_least.scenario).empty()) << ecaso::Validate(*at_least.scenario).front().message;
  for (const double radius : {0.99 * least, 0.0, -5.0, std::nan(""), HUGE_VAL, 10001.0}) {
    settings.radius = radius;
    const auto out = ecaso::GenerateScenario(settings);
    EXPECT_FALSE(out.scenario) << radius;
    EXPECT_EQ(out.error.rfind("radius ", 0), 0u) << radius << ": " << out.error;
  }
  settings.radius.reset();
  settings.dimensions = 2;
  EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("dims ", 0), 0u);
  settings.dimensions = 3;
  settings.level = 50.0;
  EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("level ", 0), 0u);
  settings.level.reset();
  settings.layout = GeneratedLayout::kCircle;
  settings.radius = 100.0;
  EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("radius ", 0), 0u);
}

// A small sphere swap flies under the default planner: every UAV through the middle, none in contact.
TEST(GeneratedSphere, TwentyFourUavsSwapWithoutACollision) {
  for (const std::uint64_t seed : {1u, 2u}) {
    GeneratorSettings settings;
    settings.layout = GeneratedLayout::kSphere;
    settings.dimensions = 3;
    settings.uavs = 24;
    settings.seed = seed;
    const ecaso::MissionResult result = ecaso::RunMission(*ecaso::GenerateScenario(settings).scenario);
    EXPECT_EQ(result.status, ecaso::MissionStatus::kCompleted) << seed;
    EXPECT_EQ(result.metrics.collisions, 0) << seed;
  }
}

TEST(Generator, BadSettingsNameTheSetting) {
  GeneratorSettings settings;
  settings.uavs = 0;
  auto out = ecaso::GenerateScenario(settings);
  EXPECT_FALSE(out.scenario);
  EXPECT_EQ(out.error.rfind("uavs ", 0), 0u) << out.error;
  settings.uavs = ecaso::kMaxGeneratedUavs + 1;
  EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("uavs ", 0), 0u);
  settings.uavs = 4;
  for (double sigma : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    settings.sigma = sigma;
    out = ecaso::GenerateScenario(settings);
    EXPECT_FALSE(out.scenario);
    EXPECT_EQ(out.error.rfind("sigma ", 0), 0u) << out.error;
  }
}

// --dims 3 lifts the 2D layout: the horizontal part is its 2D twin's bit for bit (same seed), the
// altitudes stay within the clearance of the [0, 100] m band, --level puts every UAV at one
// altitude, and the 3D scenario passes Validate.
TEST(Generator, ThreeDimensionsLiftTheSameHorizontalLayout) {
  for (const GeneratedLayout layout : {GeneratedLayout::kRandom, GeneratedLayout::kCircle}) {
    GeneratorSettings settings;
    settings.layout = layout;
    settings.uavs = 200;
    settings.seed = 7;
    const Scenario flat = *ecaso::GenerateScenario(settings).scenario;
    settings.dimensions = 3;
    const Scenario lifted = *ecaso::GenerateScenario(settings).scenario;
    ASSERT_EQ(lifted.dimensions, 3);
    ASSERT_TRUE(lifted.altitude);
    EXPECT_EQ(lifted.altitude->min, 0.0);
    EXPECT_EQ(lifted.altitude->max, 100.0);
    ASSERT_EQ(lifted.uavs.size(), flat.uavs.size());
    double least = INFINITY, most = -INFINITY;
    std::set<double> altitudes;
    for (std::size_t k = 0; k < flat.uavs.size(); ++k) {
      ASSERT_EQ(lifted.uavs[k].start, flat.uavs[k].start);
      ASSERT_EQ(lifted.uavs[k].target, flat.uavs[k].target);
      for (const double z : {lifted.uavs[k].start_z, lifted.uavs[k].target_z}) {
        least = std::min(least, z);
        most = std::max(most, z);
        altitudes.insert(z);
      }
    }
    EXPECT_GE(least, 10.0);
    EXPECT_LE(most, 90.0);
    if (layout == GeneratedLayout::kRandom) {
      // 400 uniform draws on [10, 90]: the extremes come within 1 m of the ends (P of missing one
      // end is (79 / 80)^400 < 1e-2).
      EXPECT_LT(least, 11.0);
      EXPECT_GT(most, 89.0);
      EXPECT_EQ(altitudes.size(), 400u);
    } else {
      EXPECT_EQ(altitudes, std::set<double>{50.0});
    }
    const auto errors = ecaso::Validate(lifted);
    EXPECT_TRUE(errors.empty()) << errors.front().path << ": " << errors.front().message;
    settings.level = 30.0;
    const Scenario level = *ecaso::GenerateScenario(settings).scenario;
    for (const auto& u : level.uavs) {
      ASSERT_EQ(u.start_z, 30.0);
      ASSERT_EQ(u.target_z, 30.0);
    }
  }
}

TEST(Generator, ThreeDimensionSettingsAreChecked) {
  GeneratorSettings settings;
  settings.uavs = 4;
  settings.dimensions = 4;
  EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("dims ", 0), 0u);
  settings.dimensions = 3;
  {
    // Blocks in 3D are buildings from the ground, their heights inside the generator's range.
    GeneratorSettings built = settings;
    built.uavs = 32;  // room for the blocks in its square
    built.obstacles = 5;
    const ecaso::GeneratedScenario outcome = ecaso::GenerateScenario(built);
    ASSERT_TRUE(outcome.scenario.has_value()) << outcome.error;
    ASSERT_EQ(outcome.scenario->obstacles.size(), 5u);
    for (const ecaso::Obstacle& o : outcome.scenario->obstacles) {
      EXPECT_FALSE(o.lower.has_value());
      ASSERT_TRUE(o.upper.has_value());
      EXPECT_GE(*o.upper, ecaso::kGeneratedBuildingLow);
      EXPECT_LE(*o.upper, ecaso::kGeneratedBuildingHigh);
    }
    EXPECT_TRUE(ecaso::Validate(*outcome.scenario).empty());
  }
  for (const double level : {5.0, 95.0, std::nan("")}) {
    settings.level = level;
    EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("level ", 0), 0u) << level;
  }
  settings.dimensions = 2;
  settings.level = 50.0;
  EXPECT_EQ(ecaso::GenerateScenario(settings).error.rfind("level ", 0), 0u);
}

TEST(Generator, SigmaAndMethodReachEveryUav) {
  GeneratorSettings settings;
  settings.uavs = 30;
  settings.sigma = 0.001;
  settings.method = ecaso::PlannerMethod::kLinearized;
  const auto out = ecaso::GenerateScenario(settings);
  ASSERT_TRUE(out.scenario);
  EXPECT_EQ(out.scenario->planner.method, ecaso::PlannerMethod::kLinearized);
  for (const auto& u : out.scenario->uavs) EXPECT_EQ(u.sigma, 0.001);
}

// max_steps fits the fleet: twice its time bound plus 20 steps, the bound computed here from the
// layout (the longest straight flight at 5 m/s, in whole 1 s steps). Under the old fixed 2000,
// circle-10000 (a 15,955 m diameter, 3,191 steps) could not reach its targets.
TEST(GeneratedMaxSteps, IsTwiceTheTimeBoundPlusTwentySteps) {
  const std::pair<GeneratedLayout, int> fleets[] = {{GeneratedLayout::kRandom, 1},    {GeneratedLayout::kRandom, 8},
                                                    {GeneratedLayout::kRandom, 1000}, {GeneratedLayout::kCircle, 16},
                                                    {GeneratedLayout::kCircle, 10000}};
  for (const auto& [layout, k] : fleets) {
    const Scenario s = Make(layout, k, 3);
    double longest = 0.0;
    for (const auto& u : s.uavs) longest = std::max(longest, std::hypot(u.target.x() - u.start.x(), u.target.y() - u.start.y()));
    const int bound = static_cast<int>(std::ceil(longest / 5.0 - 1e-9));
    EXPECT_EQ(s.max_steps, 2 * bound + 20) << ecaso::AsString(layout) << "-" << k;
    const auto errors = ecaso::Validate(s);
    EXPECT_TRUE(errors.empty()) << ecaso::AsString(layout) << "-" << k << ": " << errors.front().message;
  }
}

// ... and that is enough: the small fleets land within it under the default planner.
TEST(GeneratedMaxSteps, SmallFleetsLandWithinIt) {
  for (const auto& [layout, k, seed] : {std::tuple{GeneratedLayout::kRandom, 8, 1}, std::tuple{GeneratedLayout::kRandom, 8, 2},
                                        std::tuple{GeneratedLayout::kRandom, 32, 1}, std::tuple{GeneratedLayout::kCircle, 16, 1}}) {
    const Scenario s = Make(layout, k, static_cast<std::uint64_t>(seed));
    const ecaso::MissionResult result = ecaso::RunMission(s);
    EXPECT_EQ(result.status, ecaso::MissionStatus::kCompleted) << ecaso::AsString(layout) << "-" << k << " seed " << seed;
  }
}

}  // namespace
