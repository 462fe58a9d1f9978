// The fleet view of the mission picture: near misses against a brute force, and pixels where the
// test's own trajectories put the conflicts and the colour ramp.
#include "ecaso/render/fleet_view.h"
#include "ecaso/render/mission_layout.h"
#include "ecaso/render/mission_png.h"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace ecaso::render {
namespace {

struct Rgb {
  int r = 0, g = 0, b = 0;
};

bool Near(const Rgb& a, const Rgb& b, int tolerance = 8) {
  return std::abs(a.r - b.r) <= tolerance && std::abs(a.g - b.g) <= tolerance && std::abs(a.b - b.b) <= tolerance;
}

Rgb FromArray(const std::array<std::uint8_t, 3>& c) { return {c[0], c[1], c[2]}; }

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  Rgb At(int x, int y) const {
    const std::size_t o = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[o], rgb[o + 1], rgb[o + 2]};
  }
  Rgb At(const Vec2& p) const { return At(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y()))); }
  bool HasColourNear(const Vec2& p, int radius, const Rgb& colour) const {
    const int cx = static_cast<int>(std::floor(p.x())), cy = static_cast<int>(std::floor(p.y()));
    for (int y = std::max(0, cy - radius); y <= std::min(height - 1, cy + radius); ++y) {
      for (int x = std::max(0, cx - radius); x <= std::min(width - 1, cx + radius); ++x) {
        if (Near(At(x, y), colour)) return true;
      }
    }
    return false;
  }
};

Image Decode(const std::vector<unsigned char>& png) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  Image out;
  if (!png_image_begin_read_from_memory(&image, png.data(), png.size())) {
    ADD_FAILURE() << image.message;
    return out;
  }
  image.format = PNG_FORMAT_RGB;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr)) ADD_FAILURE() << image.message;
  return out;
}

Trajectory Line(const std::string& id, const Vec2& from, const Vec2& to, int steps) {
  Trajectory trajectory;
  trajectory.id = id;
  for (int i = 0; i <= steps; ++i) {
    trajectory.t.push_back(i);
    trajectory.true_pos.push_back(from + (to - from) * (static_cast<double>(i) / steps));
  }
  return trajectory;
}

// With sigma 1 mm the required distance is r_a + r_b = 1 m plus a few mm: a pair 0.5 m apart is a
// near miss, one 3 m apart is not, whatever the exact root.
constexpr double kTinySigma = 1e-3;

struct FleetMission {
  Scenario scenario;
  MissionResult result;
  void Add(const std::string& id, const Vec2& from, const Vec2& to, double extra = 0.0) {
    UavSpec uav;
    uav.id = id;
    uav.start = from;
    uav.target = to;
    uav.sigma = kTinySigma;
    scenario.uavs.push_back(uav);
    result.trajectories.push_back(Line(id, from, to, 20));
    UavOutcome outcome;
    outcome.id = id;
    outcome.arrived = true;
    outcome.extra_distance = extra;
    result.uavs.push_back(outcome);
  }
};

// 36 lanes 3 m apart (y = 3 .. 108), lane 1 with 50 m extra distance (the ramp's top), and two
// head-on pairs that meet at step 10: X-Y 0.5 m apart at (150, 160.25), P-Q colliding at (60, 180).
FleetMission MakeFleet() {
  FleetMission m;
  m.scenario.name = "fleet";
  m.scenario.area = Area{Vec2(0, 0), Vec2(200, 200)};
  for (int k = 0; k < 36; ++k) {
    m.Add("L" + std::to_string(k), {10, 3.0 + 3.0 * k}, {190, 3.0 + 3.0 * k}, k == 1 ? 50.0 : 0.0);
  }
  m.Add("X", {120, 160}, {180, 160});
  m.Add("Y", {180, 160.5}, {120, 160.5});
  m.Add("P", {40, 180}, {80, 180});
  m.Add("Q", {80, 180}, {40, 180});
  CollisionEvent collision;
  collision.t = 10.0;
  collision.a = "P";
  collision.b = "Q";
  collision.position = Vec2(60, 180);
  m.result.collision_events.push_back(collision);
  m.result.metrics.collisions = 1;
  m.result.steps = 20;
  m.result.mission_time = 20.0;
  return m;
}

MissionLayout LayoutOf(const FleetMission& m, int side) {
  return ComputeMissionLayout(ComputeWorldBox(m.scenario, m.result), side, side);
}

TEST(FleetNearMisses, TheTwoHeadOnPairsAreTheOnlyNearMisses) {
  const FleetMission m = MakeFleet();
  const NearMisses misses = FindNearMisses(m.scenario, m.result);
  ASSERT_EQ(misses.count, 2u);
  ASSERT_EQ(misses.events.size(), 2u);
  std::map<std::string, NearMiss> by_pair;
  for (const NearMiss& miss : misses.events) by_pair[miss.a + miss.b] = miss;
  ASSERT_EQ(by_pair.count("XY"), 1u);
  ASSERT_EQ(by_pair.count("PQ"), 1u);
  EXPECT_NEAR(by_pair["XY"].distance, 0.5, 1e-9);
  EXPECT_NEAR(by_pair["XY"].t, 10.0, 1e-9);
  EXPECT_NEAR(by_pair["PQ"].distance, 0.0, 1e-9);
  EXPECT_GE(by_pair["XY"].required, 1.0);
  EXPECT_LT(by_pair["XY"].required, 1.05);
}

// A seeded random walk of 80 UAVs in a small box: the grid search finds exactly the episodes an
// all-pairs scan finds.
TEST(FleetNearMisses, GridSearchMatchesAllPairsBruteForce) {
  std::mt19937_64 rng(20240);
  std::uniform_real_distribution<double> start(0.0, 40.0), step(-1.5, 1.5);
  Scenario scenario;
  MissionResult result;
  for (int k = 0; k < 80; ++k) {
    UavSpec uav;
    uav.id = "U" + std::to_string(k);
    uav.sigma = 0.3 + 0.01 * (k % 5);
    scenario.uavs.push_back(uav);
    Trajectory trajectory;
    trajectory.id = uav.id;
    Vec2 p(start(rng), start(rng));
    const int steps = 20 + k % 7;  // UAVs leave at different steps
    for (int i = 0; i <= steps; ++i) {
      trajectory.t.push_back(i);
      trajectory.true_pos.push_back(p);
      p += Vec2(step(rng), step(rng));
    }
    result.trajectories.push_back(trajectory);
  }
  std::size_t brute = 0;
  for (std::size_t a = 0; a < 80; ++a) {
    for (std::size_t b = a + 1; b < 80; ++b) {
      const double required = RequiredDistance(scenario, scenario.uavs[a], scenario.uavs[b]);
      const auto& pa = result.trajectories[a].true_pos;
      const auto& pb = result.trajectories[b].true_pos;
      bool inside = false;
      for (std::size_t i = 0; i < std::min(pa.size(), pb.size()); ++i) {
        const bool now = (pa[i] - pb[i]).norm() < required;
        if (now && !inside) ++brute;
        inside = now;
      }
    }
  }
  ASSERT_GT(brute, 10u);
  EXPECT_EQ(FindNearMisses(scenario, result).count, brute);
}

TEST(FleetNearMisses, RequiredDistanceIsAtLeastTheBodiesAndGrowsWithSigma) {
  Scenario scenario;
  UavSpec a, b;
  a.radius = b.radius = 0.5;
  a.sigma = b.sigma = 1e-3;
  EXPECT_NEAR(RequiredDistance(scenario, a, b), 1.0, 0.02);
  a.sigma = b.sigma = 1.0;
  // Both means at one point with s = sqrt(2): P(|z| <= 1) = 1 - exp(-1/4) = 0.22 > 0.01, so
  // lambda is well beyond the bodies.
  EXPECT_GT(RequiredDistance(scenario, a, b), 2.0);
}

class FleetPng : public ::testing::Test {};

TEST_F(FleetPng, FromThirtyTwoUavsTheNearMissIsMarkedAtTheTrajectoriesMidpoint) {
  const FleetMission m = MakeFleet();
  ASSERT_GE(m.scenario.uavs.size(), kFleetViewMinUavs);
  RenderOptions options;
  const Image image = Decode(RenderMissionPng(m.scenario, m.result, options));
  const MissionLayout layout = LayoutOf(m, 1024);
  const Vec2 xy = WorldToPixel(layout, (Vec2(150, 160) + Vec2(150, 160.5)) / 2.0);
  EXPECT_TRUE(Near(image.At(xy), FromArray(kNearMissColour)));
  // The collision's red ring lies around P-Q's meeting point, and nowhere near X-Y.
  const Rgb red{228, 26, 28};
  EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, {60, 180}), 16, red));
  EXPECT_FALSE(image.HasColourNear(xy, 16, red));

  // Forced to the detail view, the same place shows no near-miss orange.
  options.view = View::kDetail;
  const Image detail = Decode(RenderMissionPng(m.scenario, m.result, options));
  EXPECT_FALSE(detail.HasColourNear(xy, 2, FromArray(kNearMissColour)));
}

TEST_F(FleetPng, PathsAreTheRampBlendedOverTheArea) {
  const FleetMission m = MakeFleet();
  RenderOptions options;
  options.width = options.height = 2048;  // a 2.4 px stroke: some row is fully covered
  const Image image = Decode(RenderMissionPng(m.scenario, m.result, options));
  const MissionLayout layout = LayoutOf(m, 2048);
  const Rgb area{245, 247, 250};  // the light operating area
  const auto blend = [&](const std::array<std::uint8_t, 3>& c) {
    const double a = std::round(kFleetPathAlpha * 255.0) / 255.0;
    return Rgb{static_cast<int>(std::lround(c[0] * a + area.r * (1 - a))),
               static_cast<int>(std::lround(c[1] * a + area.g * (1 - a))),
               static_cast<int>(std::lround(c[2] * a + area.b * (1 - a)))};
  };
  // The darkest pixel across each lane, midway between two trajectory points (x = 14.5 m).
  const auto darkest_across = [&](double lane_y) {
    const Vec2 centre = WorldToPixel(layout, {14.5, lane_y});
    Rgb best{255, 255, 255};
    for (int dy = -4; dy <= 4; ++dy) {
      const Rgb c = image.At(static_cast<int>(centre.x()), static_cast<int>(centre.y()) + dy);
      if (c.r + c.g + c.b < best.r + best.g + best.b) best = c;
    }
    return best;
  };
  EXPECT_TRUE(Near(darkest_across(6.0), blend(kFleetRampHigh)));  // 50 m extra: the top
  EXPECT_TRUE(Near(darkest_across(12.0), blend(kFleetRampLow)));  // none
}

TEST_F(FleetPng, FocusAndWindowLeaveOutTheOtherConflicts) {
  const FleetMission m = MakeFleet();
  const MissionLayout layout = LayoutOf(m, 1024);
  const Vec2 xy = WorldToPixel(layout, {150, 160.25});
  const Vec2 pq = WorldToPixel(layout, {60, 180});
  const Rgb orange = FromArray(kNearMissColour);
  RenderOptions focus;
  focus.focus = "X";
  const Image focused = Decode(RenderMissionPng(m.scenario, m.result, focus));
  EXPECT_TRUE(Near(focused.At(xy), orange));
  EXPECT_FALSE(focused.HasColourNear(pq, 3, orange));

  RenderOptions window;
  window.window = std::array<double, 2>{0.0, 5.0};  // both pairs meet at t = 10 s
  const Image early = Decode(RenderMissionPng(m.scenario, m.result, window));
  EXPECT_FALSE(early.HasColourNear(xy, 3, orange));
  EXPECT_FALSE(early.HasColourNear(pq, 3, orange));
}

TEST(FleetOptions, BadValuesAreRefusedByName) {
  EXPECT_EQ(ParseView("fleet"), View::kFleet);
  EXPECT_EQ(ParseView("detail"), View::kDetail);
  EXPECT_EQ(ParseView("auto"), View::kAuto);
  EXPECT_FALSE(ParseView("Fleet"));
  ASSERT_TRUE(ParseWindow("10,40.5"));
  EXPECT_EQ((*ParseWindow("10,40.5"))[1], 40.5);
  for (const char* bad : {"", "10", "40,10", "5,5", "-1,3", "1,nan", "1,inf", "a,b", "1,2,3", "1 ,2"}) {
    EXPECT_FALSE(ParseWindow(bad)) << bad;
  }
  RenderOptions options;
  options.view = View::kDetail;
  options.focus = "X";
  ASSERT_EQ(ValidateRenderOptions(options).size(), 1u);
  EXPECT_EQ(ValidateRenderOptions(options)[0].path, "focus");
  options.focus.clear();
  options.window = std::array<double, 2>{3.0, 1.0};
  ASSERT_FALSE(ValidateRenderOptions(options).empty());
  EXPECT_EQ(ValidateRenderOptions(options)[0].path, "window");

  const FleetMission m = MakeFleet();
  RenderOptions unknown;
  unknown.focus = "nobody";
  ASSERT_EQ(ValidateRenderOptionsFor(m.scenario, unknown).size(), 1u);
  EXPECT_EQ(ValidateRenderOptionsFor(m.scenario, unknown)[0].path, "focus");
  unknown.focus = "X";
  EXPECT_TRUE(ValidateRenderOptionsFor(m.scenario, unknown).empty());
}

TEST(FleetOptions, AutoSwitchesAtTheDocumentedSize) {
  Scenario scenario;
  scenario.uavs.resize(kFleetViewMinUavs - 1);
  RenderOptions options;
  EXPECT_FALSE(UsesFleetView(scenario, options));
  scenario.uavs.resize(kFleetViewMinUavs);
  EXPECT_TRUE(UsesFleetView(scenario, options));
  options.view = View::kDetail;
  EXPECT_FALSE(UsesFleetView(scenario, options));
}

// ---- 3D ----

/// The fleet flown in 3D: every UAV level at 50 m, but Y at `y_altitude` and lanes 2 and 4 at 25
/// and 75 m, in the airspace from 0 to 100 m.
FleetMission MakeFleet3d(double y_altitude) {
  FleetMission m = MakeFleet();
  m.scenario.dimensions = 3;
  m.scenario.altitude = AltitudeBand{0.0, 100.0};
  for (Trajectory& trajectory : m.result.trajectories) {
    const double z = trajectory.id == "Y" ? y_altitude : trajectory.id == "L2" ? 25.0 : trajectory.id == "L4" ? 75.0 : 50.0;
    trajectory.true_z.assign(trajectory.true_pos.size(), z);
  }
  return m;
}

TEST(FleetNearMisses, InThreeDimensionsAPairStackedApartIsNoNearMiss) {
  // X and Y pass 0.5 m apart in the plane: 30 m apart in altitude, they never come near; 0.3 m
  // apart, they are sqrt(0.5^2 + 0.3^2) m apart at their closest.
  const NearMisses apart = FindNearMisses(MakeFleet3d(80.0).scenario, MakeFleet3d(80.0).result);
  ASSERT_EQ(apart.count, 1u);
  EXPECT_EQ(apart.events[0].a + apart.events[0].b, "PQ");
  const FleetMission close = MakeFleet3d(50.3);
  const NearMisses near = FindNearMisses(close.scenario, close.result);
  ASSERT_EQ(near.count, 2u);
  std::map<std::string, NearMiss> by_pair;
  for (const NearMiss& miss : near.events) by_pair[miss.a + miss.b] = miss;
  ASSERT_EQ(by_pair.count("XY"), 1u);
  EXPECT_NEAR(by_pair["XY"].distance, std::hypot(0.5, 0.3), 1e-9);
}

TEST(FleetNearMisses, InThreeDimensionsTheRequiredDistanceTakesTheLargerSigma) {
  // sigma 1 m, vertical 1.5 m: the required distance is the plane's with sigma 1.5 m when that is
  // the larger, and never below the plane's with sigma 1 m.
  Scenario three_d;
  three_d.dimensions = 3;
  UavSpec a;
  a.sigma = 1.0;
  a.sigma_vertical = 1.5;
  Scenario plane;
  UavSpec wide;
  wide.sigma = 1.5;
  const double required = RequiredDistance(three_d, a, a);
  EXPECT_DOUBLE_EQ(required, std::max(RequiredDistance(plane, a, a), RequiredDistance(plane, wide, wide)));
  EXPECT_GT(required, RequiredDistance(plane, a, a));
}

TEST_F(FleetPng, InThreeDimensionsPathsTakeTheAltitudeColourBlendedOverTheArea) {
  const FleetMission m = MakeFleet3d(50.0);
  RenderOptions options;
  options.width = options.height = 2048;  // a 2.4 px stroke: some row is fully covered
  const Image image = Decode(RenderMissionPng(m.scenario, m.result, options));
  const MissionLayout layout = ComputeMissionLayout(ComputeWorldBox(m.scenario, m.result), 2048, 2048,
                                                    ComputeProfileExtent(m.scenario, m.result));
  const Rgb area{245, 247, 250};
  const auto blend = [&](const Rgb& c) {
    const double a = std::round(kFleetPathAlpha * 255.0) / 255.0;
    return Rgb{static_cast<int>(std::lround(c.r * a + area.r * (1 - a))),
               static_cast<int>(std::lround(c.g * a + area.g * (1 - a))),
               static_cast<int>(std::lround(c.b * a + area.b * (1 - a)))};
  };
  const auto darkest_across = [&](double lane_y) {
    const Vec2 centre = WorldToPixel(layout, {14.5, lane_y});
    Rgb best{255, 255, 255};
    for (int dy = -4; dy <= 4; ++dy) {
      const Rgb c = image.At(static_cast<int>(centre.x()), static_cast<int>(centre.y()) + dy);
      if (c.r + c.g + c.b < best.r + best.g + best.b) best = c;
    }
    return best;
  };
  // Viridis at a quarter, a half and three quarters of the band are its stops 2, 4 and 6; lane 1's
  // extra distance, the top of the 2D ramp, does not colour a 3D path.
  EXPECT_TRUE(Near(darkest_across(9.0), blend({59, 82, 139})));    // L2, 25 m
  EXPECT_TRUE(Near(darkest_across(12.0), blend({33, 144, 140})));  // L3, 50 m
  EXPECT_TRUE(Near(darkest_across(15.0), blend({93, 200, 99})));   // L4, 75 m
  EXPECT_TRUE(Near(darkest_across(6.0), blend({33, 144, 140})));   // L1, 50 m
}

}  // namespace
}  // namespace ecaso::render
