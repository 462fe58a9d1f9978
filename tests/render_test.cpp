// The mission picture: options, layout, and facts about the pixels of hand-made missions,
// read back with libpng. Colours are the published Okabe-Ito values, not the renderer's table.
#include "ecaso/render/mission_caption.h"
#include "ecaso/render/fleet_view.h"
#include "ecaso/render/mission_layout.h"
#include "ecaso/render/mission_png.h"
#include "polygon_fill.h"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ecaso::render {
namespace {

struct Rgb {
  int r = 0, g = 0, b = 0;
};

// Okabe & Ito (2008): blue, orange, bluish green, reddish purple; the first four UAVs' colours.
constexpr Rgb kBlue{0, 114, 178};
constexpr Rgb kOrange{230, 159, 0};
constexpr Rgb kBluishGreen{0, 158, 115};
constexpr Rgb kReddishPurple{204, 121, 167};
// Documented in mission_png.h.
constexpr Rgb kLightBackground{255, 255, 255};
constexpr Rgb kDarkBackground{24, 26, 31};
// The collision red on the light background (ColorBrewer Set1 red), outside the palette.
constexpr Rgb kCollisionRed{228, 26, 28};
// Obstacles on the light background, documented in mission_png.h.
constexpr Rgb kObstacleFill{184, 190, 201};
constexpr Rgb kObstacleBuffer{226, 220, 210};

// Fully covered pixels of an opaque stroke keep the exact colour after the MSAA resolve;
// edge pixels blend with what lies below and fall outside this tolerance.
constexpr int kColourTolerance = 8;

bool Near(const Rgb& a, const Rgb& b, int tolerance = kColourTolerance) {
  return std::abs(a.r - b.r) <= tolerance && std::abs(a.g - b.g) <= tolerance && std::abs(a.b - b.b) <= tolerance;
}

struct DecodedImage {
  int width = 0;
  int height = 0;
  std::vector<unsigned char> rgb;  // top-down rows

  Rgb At(int x, int y) const {
    const std::size_t offset = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[offset], rgb[offset + 1], rgb[offset + 2]};
  }

  /// Whether a pixel within `radius` px (a square window) of (x, y) has this colour.
  bool HasColourNear(const Vec2& pixel, int radius, const Rgb& colour) const {
    const int cx = static_cast<int>(std::floor(pixel.x()));
    const int cy = static_cast<int>(std::floor(pixel.y()));
    for (int y = std::max(0, cy - radius); y <= std::min(height - 1, cy + radius); ++y) {
      for (int x = std::max(0, cx - radius); x <= std::min(width - 1, cx + radius); ++x) {
        if (Near(At(x, y), colour)) return true;
      }
    }
    return false;
  }
};

/// Decodes with libpng's simplified API; fails the test when libpng rejects the bytes.
DecodedImage DecodePng(const std::vector<unsigned char>& png) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, png.data(), png.size())) {
    ADD_FAILURE() << "libpng cannot read the PNG: " << image.message;
    return {};
  }
  const bool is_rgb8 = image.format == PNG_FORMAT_RGB;
  image.format = PNG_FORMAT_RGB;
  DecodedImage decoded;
  decoded.width = static_cast<int>(image.width);
  decoded.height = static_cast<int>(image.height);
  decoded.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, decoded.rgb.data(), 0, nullptr)) {
    ADD_FAILURE() << "libpng failed to decode the PNG: " << image.message;
    png_image_free(&image);
    return {};
  }
  EXPECT_TRUE(is_rgb8) << "expected an 8-bit RGB PNG, format " << image.format;
  return decoded;
}

UavSpec MakeUav(const std::string& id, const Vec2& start, const Vec2& target) {
  UavSpec uav;
  uav.id = id;
  uav.start = start;
  uav.target = target;
  return uav;
}

/// A straight flight from start to target in `steps` equal steps, with fixes and estimates on
/// the path (so that only true paths and markers carry the UAV's exact colour).
Trajectory StraightTrajectory(const UavSpec& uav, int steps) {
  Trajectory trajectory;
  trajectory.id = uav.id;
  for (int i = 0; i <= steps; ++i) {
    const Vec2 position = uav.start + (uav.target - uav.start) * (static_cast<double>(i) / steps);
    trajectory.t.push_back(i);
    trajectory.true_pos.push_back(position);
    if (i == steps) break;
    trajectory.gps.push_back(position);
    trajectory.estimate.push_back(position);
    trajectory.velocity.push_back((uav.target - uav.start) / steps);
  }
  return trajectory;
}

/// Three UAVs in separate horizontal lanes of a 100 m area: y = 20, 50 and 80 m.
struct LaneMission {
  Scenario scenario;
  MissionResult result;
};

LaneMission MakeLaneMission() {
  LaneMission mission;
  mission.scenario.name = "three lanes";
  mission.scenario.area = Area{Vec2(0, 0), Vec2(100, 100)};
  mission.scenario.uavs = {MakeUav("A", {10, 20}, {90, 20}), MakeUav("B", {90, 50}, {10, 50}),
                           MakeUav("C", {10, 80}, {90, 80})};
  mission.result.name = mission.scenario.name;
  mission.result.steps = 16;
  mission.result.mission_time = 16.0;
  mission.result.metrics.safety_distance = 3.74;
  for (const UavSpec& uav : mission.scenario.uavs) mission.result.trajectories.push_back(StraightTrajectory(uav, 16));
  return mission;
}

/// Two UAVs crossing at the centre of a 100 m area, with a collision recorded there.
LaneMission MakeCrossingMission(bool with_collision) {
  LaneMission mission;
  mission.scenario.name = "crossing";
  mission.scenario.area = Area{Vec2(0, 0), Vec2(100, 100)};
  mission.scenario.uavs = {MakeUav("U1", {10, 10}, {90, 90}), MakeUav("U2", {10, 90}, {90, 10})};
  mission.result.steps = 20;
  mission.result.mission_time = 20.0;
  for (const UavSpec& uav : mission.scenario.uavs) mission.result.trajectories.push_back(StraightTrajectory(uav, 20));
  if (with_collision) {
    CollisionEvent collision;
    collision.t = 10.0;
    collision.a = "U1";
    collision.b = "U2";
    collision.position = Vec2(50, 50);
    collision.distance = 0.0;
    mission.result.collision_events.push_back(collision);
    mission.result.metrics.collisions = 1;
  }
  return mission;
}

double DistanceToSegment(const Vec2& point, const Vec2& a, const Vec2& b) {
  const Vec2 along = b - a;
  const double t = std::clamp((point - a).dot(along) / along.squaredNorm(), 0.0, 1.0);
  return (point - (a + t * along)).norm();
}

TEST(RenderOptionsTest, DefaultsAreValid) { EXPECT_TRUE(ValidateRenderOptions(RenderOptions{}).empty()); }

TEST(RenderOptionsTest, SidesAtTheLimitsAreValid) {
  RenderOptions options;
  options.width = 16;
  options.height = 4096;
  EXPECT_TRUE(ValidateRenderOptions(options).empty());
}

TEST(RenderOptionsTest, EachBadFieldIsNamed) {
  RenderOptions options;
  options.width = 15;
  options.height = 4097;
  options.background = static_cast<Background>(7);
  const std::vector<FieldError> errors = ValidateRenderOptions(options);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0].path, "width");
  EXPECT_NE(errors[0].message.find("width"), std::string::npos);
  EXPECT_NE(errors[0].message.find("15"), std::string::npos);
  EXPECT_EQ(errors[1].path, "height");
  EXPECT_NE(errors[1].message.find("4097"), std::string::npos);
  EXPECT_EQ(errors[2].path, "background");
}

TEST(RenderOptionsTest, NegativeWidthIsAnError) {
  RenderOptions options;
  options.width = -1024;
  const std::vector<FieldError> errors = ValidateRenderOptions(options);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "width");
}

TEST(RenderOptionsTest, ParseBackgroundAcceptsOnlyTheTwoNames) {
  EXPECT_EQ(ParseBackground("light"), Background::kLight);
  EXPECT_EQ(ParseBackground("dark"), Background::kDark);
  EXPECT_EQ(ParseBackground("Dark"), std::nullopt);
  EXPECT_EQ(ParseBackground(""), std::nullopt);
  EXPECT_EQ(ParseBackground("light "), std::nullopt);
  EXPECT_EQ(ParseBackground(AsString(Background::kDark)), Background::kDark);
}

TEST(RenderOptionsTest, RenderRejectsInvalidOptionsWithoutCrashing) {
  const LaneMission mission = MakeLaneMission();
  RenderOptions options;
  options.height = 0;
  EXPECT_THROW(RenderMissionPng(mission.scenario, mission.result, options), std::invalid_argument);
}

TEST(MissionLayoutTest, SquareAreaInSquareImage) {
  // 1024 px: margins 64 left, 136 right, 60 top, 120 bottom leave 824 x 844 px. The view is the
  // 100 m area plus 4 m a side, 108 m, so 824 / 108 px/m, and it is centred vertically:
  // top = 60 + (844 - 824) / 2 = 70.
  const MissionLayout layout = ComputeMissionLayout({Vec2(0, 0), Vec2(100, 100)}, 1024, 1024);
  const double ppm = 824.0 / 108.0;
  EXPECT_NEAR(layout.pixels_per_metre, ppm, 1e-9);
  EXPECT_NEAR(layout.plot_left, 64.0, 1e-9);
  EXPECT_NEAR(layout.plot_top, 70.0, 1e-9);
  EXPECT_NEAR(layout.plot_width, 824.0, 1e-9);
  EXPECT_NEAR(layout.plot_height, 824.0, 1e-9);
  const Vec2 origin = WorldToPixel(layout, {0, 0});
  EXPECT_NEAR(origin.x(), 64.0 + 4.0 * ppm, 1e-9);
  EXPECT_NEAR(origin.y(), 70.0 + 104.0 * ppm, 1e-9);
  const Vec2 far_corner = WorldToPixel(layout, {100, 100});
  EXPECT_NEAR(far_corner.x(), 64.0 + 104.0 * ppm, 1e-9);
  EXPECT_NEAR(far_corner.y(), 70.0 + 4.0 * ppm, 1e-9);
}

TEST(MissionLayoutTest, WideImageKeepsTrueAspectRatioAndCentres) {
  // 2048 x 1024: s = 1, room 1848 x 844 px, so the height limits: 844 / 108 px/m, and the
  // 844 px square plot sits at left = 64 + (1848 - 844) / 2 = 566.
  const MissionLayout layout = ComputeMissionLayout({Vec2(0, 0), Vec2(100, 100)}, 2048, 1024);
  const double ppm = 844.0 / 108.0;
  EXPECT_NEAR(layout.pixels_per_metre, ppm, 1e-9);
  EXPECT_NEAR(layout.plot_left, 566.0, 1e-9);
  EXPECT_NEAR(layout.plot_top, 60.0, 1e-9);
  const Vec2 a = WorldToPixel(layout, {10, 30});
  const Vec2 b = WorldToPixel(layout, {40, 70});
  EXPECT_NEAR(b.x() - a.x(), 30.0 * ppm, 1e-9);
  EXPECT_NEAR(a.y() - b.y(), 40.0 * ppm, 1e-9);
}

TEST(MissionLayoutTest, HalfSizeImageHalvesTheMargins) {
  // 512 px: s = 0.5, margins 32, 68, 30, 60 leave 412 x 422 px for 108 m.
  const MissionLayout layout = ComputeMissionLayout({Vec2(0, 0), Vec2(100, 100)}, 512, 512);
  EXPECT_NEAR(layout.scale, 0.5, 1e-12);
  EXPECT_NEAR(layout.pixels_per_metre, 412.0 / 108.0, 1e-9);
  EXPECT_NEAR(layout.plot_left, 32.0, 1e-9);
  EXPECT_NEAR(layout.plot_top, 35.0, 1e-9);
}

TEST(MissionLayoutTest, WorldBoxIsTheAreaWhenGiven) {
  const LaneMission mission = MakeLaneMission();
  const WorldBox box = ComputeWorldBox(mission.scenario, mission.result);
  EXPECT_EQ(box.min, Vec2(0, 0));
  EXPECT_EQ(box.max, Vec2(100, 100));
}

TEST(MissionLayoutTest, WorldBoxWithoutAreaPadsTheBoundingBox) {
  Scenario scenario;
  scenario.uavs = {MakeUav("A", {0, 0}, {40, 0})};
  MissionResult result;
  Trajectory trajectory;
  trajectory.id = "A";
  trajectory.true_pos = {Vec2(0, 0), Vec2(20, 6), Vec2(40, 0)};
  result.trajectories = {trajectory};
  // Bounding box [0, 40] x [0, 6]; 5% of 40 m is 2 m a side.
  const WorldBox box = ComputeWorldBox(scenario, result);
  EXPECT_NEAR(box.min.x(), -2.0, 1e-12);
  EXPECT_NEAR(box.min.y(), -2.0, 1e-12);
  EXPECT_NEAR(box.max.x(), 42.0, 1e-12);
  EXPECT_NEAR(box.max.y(), 8.0, 1e-12);
}

Obstacle MakeRectangle(const std::string& name, const Vec2& min, const Vec2& max, double buffer = 0.0) {
  Obstacle obstacle;
  obstacle.name = name;
  obstacle.outer = {min, {max.x(), min.y()}, max, {min.x(), max.y()}};
  obstacle.buffer = buffer;
  return obstacle;
}

Obstacle MakeCircle(const std::string& name, const Vec2& center, double radius, double buffer = 0.0) {
  Obstacle obstacle;
  obstacle.name = name;
  obstacle.shape = ObstacleShape::kCircle;
  obstacle.center = center;
  obstacle.radius = radius;
  obstacle.buffer = buffer;
  return obstacle;
}

TEST(MissionLayoutTest, WorldBoxTakesInNearObstaclesAndLeavesFarOnes) {
  Scenario scenario;
  scenario.uavs = {MakeUav("A", {0, 0}, {40, 0})};
  // Points span [0, 40] x [0, 0]: obstacles within 25% of 40 m = 10 m join. The block's
  // buffered box [4, 16] x [2, 9] does; the mast at y = 95..105 does not.
  scenario.obstacles = {MakeRectangle("block", {5, 3}, {15, 8}, 1.0), MakeCircle("mast", {20, 100}, 5.0)};
  const WorldBox box = ComputeWorldBox(scenario, MissionResult{});
  // [0, 40] x [0, 9], padded by 5% of 40 m.
  EXPECT_NEAR(box.min.x(), -2.0, 1e-12);
  EXPECT_NEAR(box.min.y(), -2.0, 1e-12);
  EXPECT_NEAR(box.max.x(), 42.0, 1e-12);
  EXPECT_NEAR(box.max.y(), 11.0, 1e-12);
}

TEST(MissionLayoutTest, WorldBoxTakesInOnlyTheNearPartOfAHugeZone) {
  Scenario scenario;
  scenario.uavs = {MakeUav("A", {0, 0}, {40, 0})};
  scenario.obstacles = {MakeRectangle("zone", {-5000, -5000}, {-5, 5000})};
  // The zone's part within 10 m of [0, 40] x [0, 0] is [-10, -5] x [-10, 10]: the box becomes
  // [-10, 40] x [-10, 10], padded by 5% of 50 m.
  const WorldBox box = ComputeWorldBox(scenario, MissionResult{});
  EXPECT_NEAR(box.min.x(), -12.5, 1e-12);
  EXPECT_NEAR(box.min.y(), -12.5, 1e-12);
  EXPECT_NEAR(box.max.x(), 42.5, 1e-12);
  EXPECT_NEAR(box.max.y(), 12.5, 1e-12);
}

TEST(MissionLayoutTest, WorldBoxTakesInWaypoints) {
  Scenario scenario;
  scenario.uavs = {MakeUav("A", {0, 0}, {40, 0})};
  scenario.uavs[0].waypoints = {Waypoint{Vec2(20, 20), 1.0}};
  const WorldBox box = ComputeWorldBox(scenario, MissionResult{});
  EXPECT_NEAR(box.max.y(), 22.0, 1e-12);
  EXPECT_NEAR(box.min.y(), -2.0, 1e-12);
}

double ShoelaceArea(const std::vector<Vec2>& ring) {
  double twice = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[(i + 1) % ring.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return std::abs(twice) / 2.0;
}

TEST(PolygonFillTest, TrianglesCoverTheRingLessItsHole) {
  // A U (non-convex, clockwise) with a square hole in its base (anticlockwise).
  const std::vector<Vec2> u = {{0, 0}, {0, 30}, {10, 30}, {10, 10}, {20, 10}, {20, 30}, {30, 30}, {30, 0}};
  const std::vector<Vec2> hole = {{12, 3}, {18, 3}, {18, 7}, {12, 7}};
  const std::vector<Vec2> triangles = TessellateEvenOdd({u, hole});
  ASSERT_EQ(triangles.size() % 3, 0u);
  double area = 0.0;
  for (std::size_t i = 0; i < triangles.size(); i += 3) {
    area += ShoelaceArea({triangles[i], triangles[i + 1], triangles[i + 2]});
    // No triangle reaches into the notch or the hole: its centroid lies in neither.
    const Vec2 centroid = (triangles[i] + triangles[i + 1] + triangles[i + 2]) / 3.0;
    EXPECT_FALSE(centroid.x() > 10 && centroid.x() < 20 && centroid.y() > 10) << centroid.transpose();
    EXPECT_FALSE(centroid.x() > 12 && centroid.x() < 18 && centroid.y() > 3 && centroid.y() < 7)
        << centroid.transpose();
  }
  // 30 x 30 less the 10 x 20 notch less the 6 x 4 hole.
  EXPECT_NEAR(area, 900.0 - 200.0 - 24.0, 1e-9);
  EXPECT_TRUE(TessellateEvenOdd({{{0, 0}, {1, 1}}}).empty());
}

TEST(MissionLayoutTest, WorldBoxOfOnePointHasAtLeastAMetreOfPadding) {
  Scenario scenario;
  scenario.uavs = {MakeUav("A", {5, 5}, {5, 5})};
  const WorldBox box = ComputeWorldBox(scenario, MissionResult{});
  EXPECT_NEAR(box.min.x(), 4.0, 1e-12);
  EXPECT_NEAR(box.max.y(), 6.0, 1e-12);
}

std::string JoinCaption(const std::vector<CaptionItem>& items) {
  std::string joined;
  for (const CaptionItem& item : items) joined += item.text + " | ";
  return joined;
}

const CaptionItem* FindItem(const std::vector<CaptionItem>& items, const std::string& prefix) {
  for (const CaptionItem& item : items) {
    if (item.text.rfind(prefix, 0) == 0) return &item;
  }
  return nullptr;
}

TEST(MissionCaptionTest, StatesTheFacts) {
  LaneMission mission = MakeLaneMission();
  mission.scenario.epsilon = 0.05;
  mission.result.mission_time = 31.04;
  mission.result.metrics.extra_distance = 12.345;
  mission.result.metrics.collisions = 2;
  const std::vector<CaptionItem> items = BuildCaption(mission.scenario, mission.result);
  const std::string text = JoinCaption(items);
  EXPECT_NE(text.find("ε = 0.05 |"), std::string::npos) << text;
  EXPECT_NE(text.find("σ = 1 m |"), std::string::npos) << text;
  EXPECT_NE(text.find("mission time: 31.0 s"), std::string::npos) << text;
  EXPECT_NE(text.find("extra distance: 12.3 m"), std::string::npos) << text;
  EXPECT_NE(text.find("safety distance λ: 3.74 m"), std::string::npos) << text;
  const CaptionItem* collisions = FindItem(items, "collisions: 2");
  ASSERT_NE(collisions, nullptr) << text;
  EXPECT_TRUE(collisions->alert);
  EXPECT_EQ(text.find("paper"), std::string::npos) << "the default method is not the paper's variant: " << text;
}

TEST(MissionCaptionTest, LabelsThePaperOnlyVariants) {
  LaneMission mission = MakeLaneMission();
  mission.scenario.planner.method = ecaso::PlannerMethod::kMiqp;  // paper-l1 is a miqp form
  mission.scenario.planner.separation = SeparationForm::kPaperL1;
  mission.scenario.planner.chance_formula = ChanceFormula::kPaperQ2;
  const std::vector<CaptionItem> items = BuildCaption(mission.scenario, mission.result);
  const CaptionItem* method = FindItem(items, "method:");
  ASSERT_NE(method, nullptr);
  EXPECT_NE(method->text.find("the paper's"), std::string::npos) << method->text;
  const CaptionItem* chance = FindItem(items, "chance formula:");
  ASSERT_NE(chance, nullptr) << JoinCaption(items);
  EXPECT_NE(chance->text.find("the paper's"), std::string::npos) << chance->text;
}

TEST(MissionCaptionTest, SigmaRangeAndPerPairSafetyDistance) {
  LaneMission mission = MakeLaneMission();
  mission.scenario.uavs[0].sigma = 0.5;
  mission.scenario.uavs[2].sigma = 2.0;
  mission.result.metrics.safety_distance.reset();
  PairDiagnostic low;
  low.lambda = 2.5;
  PairDiagnostic high;
  high.lambda = 4.25;
  mission.result.diagnostics = {high, low};
  const std::string text = JoinCaption(BuildCaption(mission.scenario, mission.result));
  EXPECT_NE(text.find("σ = 0.5–2 m"), std::string::npos) << text;
  EXPECT_NE(text.find("2.50–4.25 m (per pair)"), std::string::npos) << text;
}

TEST(MissionCaptionTest, FormattingNeverShowsMinusZero) {
  EXPECT_EQ(FormatFixed(-0.04, 1), "0.0");
  EXPECT_EQ(FormatFixed(-0.06, 1), "-0.1");
  EXPECT_EQ(FormatShort(0.0100), "0.01");
}

class MissionPngTest : public ::testing::Test {
 protected:
  static DecodedImage Render(const LaneMission& mission, const RenderOptions& options = {}) {
    const std::vector<unsigned char> png = RenderMissionPng(mission.scenario, mission.result, options);
    return DecodePng(png);
  }
};

TEST_F(MissionPngTest, HasTheRequestedDimensions) {
  RenderOptions options;
  options.width = 640;
  options.height = 360;
  const DecodedImage image = Render(MakeLaneMission(), options);
  EXPECT_EQ(image.width, 640);
  EXPECT_EQ(image.height, 360);
}

TEST_F(MissionPngTest, ExtremeSizesRender) {
  const LaneMission mission = MakeLaneMission();
  for (const auto& [width, height] : std::vector<std::pair<int, int>>{{16, 16}, {4096, 16}, {16, 1200}}) {
    RenderOptions options;
    options.width = width;
    options.height = height;
    const DecodedImage image = Render(mission, options);
    EXPECT_EQ(image.width, width);
    EXPECT_EQ(image.height, height);
  }
}

TEST_F(MissionPngTest, CornersShowTheBackground) {
  const LaneMission mission = MakeLaneMission();
  for (const auto& [background, colour] :
       std::vector<std::pair<Background, Rgb>>{{Background::kLight, kLightBackground},
                                              {Background::kDark, kDarkBackground}}) {
    RenderOptions options;
    options.background = background;
    const DecodedImage image = Render(mission, options);
    ASSERT_EQ(image.width, 1024);
    for (const auto& [x, y] : std::array<std::pair<int, int>, 4>{{{0, 0}, {1023, 0}, {0, 1023}, {1023, 1023}}}) {
      EXPECT_TRUE(Near(image.At(x, y), colour, 0)) << AsString(background) << " corner " << x << "," << y;
    }
  }
}

TEST_F(MissionPngTest, EachUavColourLiesAlongItsOwnPathOnly) {
  const LaneMission mission = MakeLaneMission();
  const RenderOptions options;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  const std::array<Rgb, 3> colours = {kBlue, kOrange, kBluishGreen};

  for (std::size_t k = 0; k < colours.size(); ++k) {
    const Trajectory& own = mission.result.trajectories[k];
    for (const Vec2& point : own.true_pos) {
      EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, point), 3, colours[k]))
          << own.id << " missing near (" << point.x() << ", " << point.y() << ")";
    }
    for (std::size_t other = 0; other < colours.size(); ++other) {
      if (other == k) continue;
      for (const Vec2& point : mission.result.trajectories[other].true_pos) {
        EXPECT_FALSE(image.HasColourNear(WorldToPixel(layout, point), 3, colours[k]))
            << own.id << "'s colour found on " << mission.result.trajectories[other].id << "'s path";
      }
    }
    // Inside the plot, the colour is only ever within marker size (start ring, target cross,
    // arrowheads: under 10 px) of the UAV's own start-target segment.
    const Vec2 from = WorldToPixel(layout, mission.scenario.uavs[k].start);
    const Vec2 to = WorldToPixel(layout, mission.scenario.uavs[k].target);
    int stray_pixels = 0;
    for (int y = static_cast<int>(layout.plot_top); y < static_cast<int>(layout.plot_top + layout.plot_height); ++y) {
      for (int x = static_cast<int>(layout.plot_left); x < static_cast<int>(layout.plot_left + layout.plot_width);
           ++x) {
        if (Near(image.At(x, y), colours[k]) && DistanceToSegment({x + 0.5, y + 0.5}, from, to) > 12.0) {
          ++stray_pixels;
        }
      }
    }
    EXPECT_EQ(stray_pixels, 0) << own.id;
  }
}

TEST_F(MissionPngTest, UavColoursFollowThePaletteOrderOnDark) {
  LaneMission mission = MakeLaneMission();
  mission.scenario.uavs.push_back(MakeUav("D", {10, 65}, {90, 65}));
  mission.result.trajectories.push_back(StraightTrajectory(mission.scenario.uavs.back(), 16));
  RenderOptions options;
  options.background = Background::kDark;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, {50, 65}), 3, kReddishPurple));
  EXPECT_FALSE(image.HasColourNear(WorldToPixel(layout, {50, 20}), 3, kReddishPurple));
  EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, {50, 20}), 3, kBlue));
}

TEST_F(MissionPngTest, NinthUavGetsTheFirstHueShaded) {
  LaneMission mission;
  mission.scenario.area = Area{Vec2(0, 0), Vec2(100, 100)};
  for (int k = 0; k < 9; ++k) {
    const double lane = 10.0 * (k + 1);
    mission.scenario.uavs.push_back(MakeUav(std::string("U") + std::to_string(k + 1), {10, lane}, {90, lane}));
    mission.result.trajectories.push_back(StraightTrajectory(mission.scenario.uavs.back(), 16));
  }
  const RenderOptions options;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  // 60% of Okabe-Ito blue (0, 114, 178), as documented for the second cycle on light.
  const Rgb shaded_blue{0, 68, 107};
  EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, {50, 90}), 3, shaded_blue));
  EXPECT_FALSE(image.HasColourNear(WorldToPixel(layout, {50, 90}), 3, kBlue));
  EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, {50, 10}), 3, kBlue));
  EXPECT_FALSE(image.HasColourNear(WorldToPixel(layout, {50, 10}), 3, shaded_blue));
}

TEST_F(MissionPngTest, CollisionIsMarkedInRed) {
  const RenderOptions options;
  const LaneMission colliding = MakeCrossingMission(true);
  const LaneMission clean = MakeCrossingMission(false);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(colliding.scenario, colliding.result), options.width, options.height);
  const Vec2 collision = WorldToPixel(layout, colliding.result.collision_events[0].position);

  const DecodedImage marked = Render(colliding, options);
  EXPECT_TRUE(marked.HasColourNear(collision, 20, kCollisionRed));
  // Far from the collision (the UAVs' starts), no red.
  EXPECT_FALSE(marked.HasColourNear(WorldToPixel(layout, {10, 10}), 20, kCollisionRed));

  // The same paths without a recorded collision have no red anywhere in the plot (the legend's
  // key, outside it, always shows the collision symbol).
  const DecodedImage unmarked = Render(clean, options);
  int red_pixels = 0;
  for (int y = static_cast<int>(layout.plot_top); y < static_cast<int>(layout.plot_top + layout.plot_height); ++y) {
    for (int x = static_cast<int>(layout.plot_left); x < static_cast<int>(layout.plot_left + layout.plot_width); ++x) {
      red_pixels += Near(unmarked.At(x, y), kCollisionRed);
    }
  }
  EXPECT_EQ(red_pixels, 0);
}

TEST_F(MissionPngTest, GpsFixesShowOnlyWhenAsked) {
  LaneMission mission = MakeLaneMission();
  // One fix of A, 10 m off its lane where nothing else is drawn.
  const Vec2 fix(50, 30);
  mission.result.trajectories[0].gps[8] = fix;
  RenderOptions shown;
  RenderOptions hidden;
  hidden.show_gps = false;
  const DecodedImage with_fixes = Render(mission, shown);
  const DecodedImage without_fixes = Render(mission, hidden);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), shown.width, shown.height);
  const Vec2 pixel = WorldToPixel(layout, fix);
  const Rgb dot = with_fixes.At(static_cast<int>(pixel.x()), static_cast<int>(pixel.y()));
  const Rgb bare = without_fixes.At(static_cast<int>(pixel.x()), static_cast<int>(pixel.y()));
  EXPECT_FALSE(Near(dot, bare, 2));
  // A faint dot of A's blue: bluer than the area beneath it, and not the full colour.
  EXPECT_GT(dot.b - dot.r, bare.b - bare.r + 20);
  EXPECT_FALSE(Near(dot, kBlue));
}

TEST_F(MissionPngTest, EstimatesShowOnlyWhenAsked) {
  LaneMission mission = MakeLaneMission();
  // C's estimates run 6 m below its lane, where nothing else is drawn.
  for (Vec2& estimate : mission.result.trajectories[2].estimate) estimate.y() -= 6.0;
  RenderOptions shown;
  shown.show_gps = false;
  RenderOptions hidden = shown;
  hidden.show_estimates = false;
  const DecodedImage with_estimates = Render(mission, shown);
  const DecodedImage without_estimates = Render(mission, hidden);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), shown.width, shown.height);
  // Along a dashed line, some pixels in a 40 px stretch must be green-tinted.
  int tinted_with = 0;
  int tinted_without = 0;
  const Vec2 start = WorldToPixel(layout, {40, 74});
  for (int dx = 0; dx < 40; ++dx) {
    for (int dy = -2; dy <= 2; ++dy) {
      const int x = static_cast<int>(start.x()) + dx;
      const int y = static_cast<int>(start.y()) + dy;
      const Rgb a = with_estimates.At(x, y);
      const Rgb b = without_estimates.At(x, y);
      tinted_with += a.g - a.r > 40;
      tinted_without += b.g - b.r > 40;
    }
  }
  EXPECT_GT(tinted_with, 20);
  EXPECT_EQ(tinted_without, 0);
}

TEST_F(MissionPngTest, SafetyCirclesAddPixelsAroundTheClosestApproach) {
  LaneMission mission = MakeLaneMission();
  ClosestApproach closest;
  closest.t = 8.0;
  closest.a = "A";
  closest.b = "B";
  closest.position_a = Vec2(50, 20);
  closest.position_b = Vec2(50, 50);
  closest.distance = 30.0;
  mission.result.closest_approach = closest;
  mission.result.metrics.safety_distance = 8.0;  // m: the ring passes through (58, 20)
  RenderOptions with_safety;
  with_safety.show_gps = false;
  with_safety.show_safety = true;
  RenderOptions without_safety = with_safety;
  without_safety.show_safety = false;
  const DecodedImage a = Render(mission, with_safety);
  const DecodedImage b = Render(mission, without_safety);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), 1024, 1024);
  // 45 degrees up the ring around A, (50 + 8 cos 45, 20 + 8 sin 45) m: clear of the lanes, the
  // closest-approach line and both labels.
  const double offset = 8.0 / std::sqrt(2.0);
  const Vec2 on_ring = WorldToPixel(layout, {50.0 + offset, 20.0 + offset});
  int changed = 0;
  for (int dy = -4; dy <= 4; ++dy) {
    for (int dx = -4; dx <= 4; ++dx) {
      const int x = static_cast<int>(on_ring.x()) + dx;
      const int y = static_cast<int>(on_ring.y()) + dy;
      changed += !Near(a.At(x, y), b.At(x, y), 10);
    }
  }
  EXPECT_GT(changed, 0);
}

TEST_F(MissionPngTest, SameInputGivesTheSameBytes) {
  const LaneMission mission = MakeLaneMission();
  const RenderOptions options;
  const std::vector<unsigned char> first = RenderMissionPng(mission.scenario, mission.result, options);
  const std::vector<unsigned char> second = RenderMissionPng(mission.scenario, mission.result, options);
  EXPECT_EQ(first, second);
  // The comparison can tell missions apart.
  LaneMission moved = mission;
  moved.result.trajectories[0].true_pos[8].y() += 3.0;
  EXPECT_NE(first, RenderMissionPng(moved.scenario, moved.result, options));
}

TEST_F(MissionPngTest, NoTimestampChunk) {
  const LaneMission mission = MakeLaneMission();
  const std::vector<unsigned char> png = RenderMissionPng(mission.scenario, mission.result, RenderOptions{});
  const std::string bytes(png.begin(), png.end());
  EXPECT_EQ(bytes.find("tIME"), std::string::npos);
  EXPECT_EQ(bytes.rfind("\x89PNG\r\n\x1a\n", 0), 0u);
}

TEST_F(MissionPngTest, ConcurrentRendersMatchTheSerialOnes) {
  const LaneMission lanes = MakeLaneMission();
  const LaneMission crossing = MakeCrossingMission(true);
  RenderOptions small;
  small.width = 512;
  small.height = 384;
  small.background = Background::kDark;
  const RenderOptions large;
  const std::vector<unsigned char> lanes_reference = RenderMissionPng(lanes.scenario, lanes.result, large);
  const std::vector<unsigned char> crossing_reference = RenderMissionPng(crossing.scenario, crossing.result, small);

  constexpr int kThreads = 4;
  constexpr int kRendersPerThread = 3;
  std::vector<std::vector<std::vector<unsigned char>>> outputs(kThreads);
  std::vector<std::thread> threads;
  for (int thread = 0; thread < kThreads; ++thread) {
    threads.emplace_back([&, thread] {
      for (int render = 0; render < kRendersPerThread; ++render) {
        // Alternate missions and sizes so that each thread's reused targets change size.
        const bool use_lanes = (thread + render) % 2 == 0;
        outputs[thread].push_back(use_lanes ? RenderMissionPng(lanes.scenario, lanes.result, large)
                                            : RenderMissionPng(crossing.scenario, crossing.result, small));
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int thread = 0; thread < kThreads; ++thread) {
    ASSERT_EQ(outputs[thread].size(), static_cast<std::size_t>(kRendersPerThread));
    for (int render = 0; render < kRendersPerThread; ++render) {
      const bool use_lanes = (thread + render) % 2 == 0;
      EXPECT_EQ(outputs[thread][render], use_lanes ? lanes_reference : crossing_reference)
          << "thread " << thread << " render " << render;
    }
  }
}

TEST_F(MissionPngTest, MissionWithoutTrajectoriesOrNamesRenders) {
  LaneMission mission = MakeLaneMission();
  mission.result.trajectories.clear();
  mission.scenario.name.clear();
  mission.scenario.area.reset();
  const DecodedImage image = Render(mission);
  EXPECT_EQ(image.width, 1024);
  // Starts still show: A's start ring is blue.
  const MissionLayout layout = ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), 1024, 1024);
  EXPECT_TRUE(image.HasColourNear(WorldToPixel(layout, mission.scenario.uavs[0].start), 9, kBlue));
}

/// The lane mission with a U-shaped block (a hole in its base, a 2 m buffer) between lanes A
/// and B, and a round mast with a 3 m buffer between B and C.
LaneMission MakeObstacleMission() {
  LaneMission mission = MakeLaneMission();
  Obstacle block;
  block.name = "block";
  block.outer = {{20, 25}, {20, 45}, {35, 45}, {35, 33}, {45, 33}, {45, 45}, {60, 45}, {60, 25}};
  block.holes = {{{25, 26}, {32, 26}, {32, 32}, {25, 32}}};
  block.buffer = 2.0;
  mission.scenario.obstacles = {block, MakeCircle("mast", {70, 65}, 5.0, 3.0)};
  return mission;
}

Rgb PixelAt(const DecodedImage& image, const MissionLayout& layout, const Vec2& world) {
  const Vec2 pixel = WorldToPixel(layout, world);
  return image.At(static_cast<int>(pixel.x()), static_cast<int>(pixel.y()));
}

TEST_F(MissionPngTest, ObstaclesAreFilledWithTheirHolesAndNotchesOpen) {
  const LaneMission mission = MakeObstacleMission();
  const RenderOptions options;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  // Inside the U's arms and base, clear of its name.
  for (const Vec2& inside : {Vec2(22, 43), Vec2(57, 43), Vec2(22, 27), Vec2(50, 27)}) {
    EXPECT_TRUE(Near(PixelAt(image, layout, inside), kObstacleFill)) << inside.transpose();
  }
  // The hole's middle and the notch's middle (more than the 2 m buffer from every edge) are open.
  for (const Vec2& open : {Vec2(40, 41), Vec2(28.5, 29)}) {
    const Rgb pixel = PixelAt(image, layout, open);
    EXPECT_FALSE(Near(pixel, kObstacleFill)) << open.transpose();
    EXPECT_FALSE(Near(pixel, kObstacleBuffer)) << open.transpose();
  }
  // 1 m out of the U's left edge and 1 m into its notch: the buffer band.
  EXPECT_TRUE(Near(PixelAt(image, layout, {19, 37}), kObstacleBuffer));
  EXPECT_TRUE(Near(PixelAt(image, layout, {36, 40}), kObstacleBuffer));
  // 3 m out of the U's left edge: beyond the buffer.
  EXPECT_FALSE(Near(PixelAt(image, layout, {17, 37}), kObstacleBuffer));
  // The mast: filled within 5 m, banded from 5 to 8 m, open beyond.
  EXPECT_TRUE(Near(PixelAt(image, layout, {70, 62}), kObstacleFill));
  EXPECT_TRUE(Near(PixelAt(image, layout, {70 + 6.5 / std::sqrt(2.0), 65 - 6.5 / std::sqrt(2.0)}), kObstacleBuffer));
  EXPECT_FALSE(Near(PixelAt(image, layout, {79, 65}), kObstacleBuffer));
  // Paths are drawn over obstacles: a lane through the mast keeps its colour.
  LaneMission crossed = mission;
  crossed.scenario.obstacles[1].center = Vec2(50, 80);
  const DecodedImage over = Render(crossed, options);
  EXPECT_TRUE(Near(PixelAt(over, layout, {46, 80}), kBluishGreen));
}

/// Pixels darker than any obstacle colour or the area: only text (and paths, kept away) is.
int TextPixelsIn(const DecodedImage& image, const Vec2& top_left, const Vec2& bottom_right) {
  int count = 0;
  for (int y = static_cast<int>(top_left.y()); y <= static_cast<int>(bottom_right.y()); ++y) {
    for (int x = static_cast<int>(top_left.x()); x <= static_cast<int>(bottom_right.x()); ++x) {
      const Rgb pixel = image.At(x, y);
      count += pixel.r + pixel.g + pixel.b < 250;
    }
  }
  return count;
}

TEST_F(MissionPngTest, ObstacleNamesAppearOnlyWhereTheyFit) {
  LaneMission mission = MakeLaneMission();
  // A 20 m square (150 px) holds its name; 30 squares of 1 m (8 px) hold none, and with more
  // than 24 obstacles they get no name beside them either.
  mission.scenario.obstacles = {MakeRectangle("large", {40, 55}, {60, 75})};
  for (int k = 0; k < 30; ++k) {
    const double x = 12.0 + 2.5 * k;
    mission.scenario.obstacles.push_back(MakeRectangle("small" + std::to_string(k), {x, 35}, {x + 1.0, 36}));
  }
  const RenderOptions options;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  EXPECT_GT(TextPixelsIn(image, WorldToPixel(layout, {41, 74}), WorldToPixel(layout, {59, 56})), 20);
  // Between lanes A (y = 20) and B (y = 50), around the small squares.
  EXPECT_EQ(TextPixelsIn(image, WorldToPixel(layout, {5, 46}), WorldToPixel(layout, {95, 24})), 0);
}

TEST_F(MissionPngTest, WaypointsAreMarkedWithTheirTolerance) {
  LaneMission mission = MakeLaneMission();
  // A's waypoint off its lane, with a 4 m (30 px) pass circle; C's with 0.1 m (under 1 px).
  mission.scenario.uavs[0].waypoints = {Waypoint{Vec2(50, 35), 4.0}};
  mission.scenario.uavs[2].waypoints = {Waypoint{Vec2(30, 65), 0.1}};
  LaneMission bare = MakeLaneMission();
  const RenderOptions options;
  const DecodedImage marked = Render(mission, options);
  const DecodedImage unmarked = Render(bare, options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  EXPECT_TRUE(Near(PixelAt(marked, layout, {50, 35}), kBlue));
  EXPECT_FALSE(unmarked.HasColourNear(WorldToPixel(layout, {50, 35}), 3, kBlue));
  EXPECT_TRUE(Near(PixelAt(marked, layout, {30, 65}), kBluishGreen));
  // On A's pass circle, 4 m to the right: a blue tint; none without the waypoint.
  const auto bluest = [&](const DecodedImage& image) {
    const Vec2 centre = WorldToPixel(layout, {54, 35});
    int tint = -255;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const Rgb pixel = image.At(static_cast<int>(centre.x()) + dx, static_cast<int>(centre.y()) + dy);
        tint = std::max(tint, pixel.b - pixel.r);
      }
    }
    return tint;
  };
  EXPECT_GT(bluest(marked), 60);
  EXPECT_LT(bluest(unmarked), 10);
  // C's 0.1 m circle is not drawn: 2 m out, the area is untouched.
  EXPECT_TRUE(Near(PixelAt(marked, layout, {32, 65}), PixelAt(unmarked, layout, {32, 65}), 0));
}

TEST_F(MissionPngTest, NorthArrowOnlyWhenGeodeticAndScaleBarAlways) {
  const LaneMission mission = MakeLaneMission();
  RenderOptions local;
  RenderOptions geodetic;
  geodetic.geodetic = true;
  const DecodedImage local_image = Render(mission, local);
  const DecodedImage geodetic_image = Render(mission, geodetic);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), local.width, local.height);
  const double left = layout.plot_left + layout.plot_width + 20.0 * layout.scale;
  const double bottom = layout.plot_top + layout.plot_height;
  const Vec2 arrow_top_left(left, bottom - 100.0 * layout.scale);
  const Vec2 arrow_bottom_right(left + 24.0 * layout.scale, bottom - 46.0 * layout.scale);
  EXPECT_GT(TextPixelsIn(geodetic_image, arrow_top_left, arrow_bottom_right), 40);
  EXPECT_EQ(TextPixelsIn(local_image, arrow_top_left, arrow_bottom_right), 0);
  // The scale bar's left end, at the plot's bottom, is in both.
  const Vec2 bar_top_left(left, bottom - 8.0 * layout.scale);
  const Vec2 bar_bottom_right(left + 8.0 * layout.scale, bottom);
  EXPECT_GT(TextPixelsIn(local_image, bar_top_left, bar_bottom_right), 8);
  EXPECT_GT(TextPixelsIn(geodetic_image, bar_top_left, bar_bottom_right), 8);
}

TEST_F(MissionPngTest, ObstaclesFarOutsideTheAreaStayOutOfTheMargins) {
  LaneMission mission = MakeLaneMission();
  // A zone reaching far past the plot's left edge, over the whole height; the area is fixed.
  mission.scenario.obstacles = {MakeRectangle("west", {-500, -500}, {5, 500}, 5.0)};
  const RenderOptions options;
  const DecodedImage image = Render(mission, options);
  const DecodedImage bare = Render(MakeLaneMission(), options);
  const MissionLayout layout =
      ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), options.width, options.height);
  // The left margin (tick labels) is the same pixel for pixel as without the zone.
  int changed = 0;
  for (int y = static_cast<int>(layout.plot_top); y < static_cast<int>(layout.plot_top + layout.plot_height); ++y) {
    for (int x = 0; x < static_cast<int>(layout.plot_left) - 2; ++x) changed += !Near(image.At(x, y), bare.At(x, y), 0);
  }
  EXPECT_EQ(changed, 0);
  EXPECT_TRUE(Near(PixelAt(image, layout, {0, 10}), kObstacleFill));
}

TEST_F(MissionPngTest, NonFinitePointsAreSkipped) {
  LaneMission mission = MakeLaneMission();
  mission.result.trajectories[1].true_pos[4] = Vec2(std::nan(""), 3.0);
  mission.result.trajectories[1].gps[2] = Vec2(INFINITY, 0.0);
  const DecodedImage image = Render(mission);
  EXPECT_EQ(image.height, 1024);
}

// ---- 3D: altitude colour along the paths and the side panel ----

// Viridis at nine evenly spaced stops (R's viridisLite, viridis(9)), mixed linearly in RGB.
Rgb Viridis(double fraction) {
  constexpr std::array<Rgb, 9> kStops = {{{68, 1, 84},
                                          {71, 45, 123},
                                          {59, 82, 139},
                                          {44, 114, 142},
                                          {33, 144, 140},
                                          {39, 173, 129},
                                          {93, 200, 99},
                                          {170, 220, 50},
                                          {253, 231, 37}}};
  const double position = std::clamp(fraction, 0.0, 1.0) * 8.0;
  const int low = std::min(static_cast<int>(position), 7);
  const double t = position - low;
  const auto mix = [t](int a, int b) { return static_cast<int>(std::lround(a + (b - a) * t)); };
  const Rgb& a = kStops[low];
  const Rgb& b = kStops[low + 1];
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}

/// One UAV flying east along y = 50 m from (10, 50) at 10 m to (90, 50) at 90 m, 1 m and 1 m of
/// climb a step, in a 100 m area with the airspace from 0 to 100 m.
LaneMission MakeClimbMission() {
  LaneMission mission;
  mission.scenario.name = "climb";
  mission.scenario.dimensions = 3;
  mission.scenario.altitude = AltitudeBand{0.0, 100.0};
  mission.scenario.area = Area{Vec2(0, 0), Vec2(100, 100)};
  UavSpec uav = MakeUav("A", {10, 50}, {90, 50});
  uav.start_z = 10.0;
  uav.target_z = 90.0;
  mission.scenario.uavs = {uav};
  Trajectory trajectory = StraightTrajectory(uav, 80);
  for (int i = 0; i <= 80; ++i) trajectory.true_z.push_back(10.0 + i);
  mission.result.trajectories = {trajectory};
  mission.result.steps = 80;
  mission.result.mission_time = 80.0;
  return mission;
}

MissionLayout LayoutOf3d(const LaneMission& mission, int width, int height) {
  return ComputeMissionLayout(ComputeWorldBox(mission.scenario, mission.result), width, height,
                              ComputeProfileExtent(mission.scenario, mission.result));
}

TEST(MissionLayoutTest, ThreeDimensionsPutTheSidePanelUnderTheTopView) {
  // 1024 px: the panel takes 56 + 170 px from the 844, leaving 824 x 618 px for the 108 m view:
  // 618 / 108 px/m, the top view 618 px square from y = 60, centred in x: 64 + (824 - 618) / 2.
  // The panel then spans x 64..888 from y = 60 + 618 + 56 = 734, 170 px tall.
  const LaneMission mission = MakeClimbMission();
  const MissionLayout layout = LayoutOf3d(mission, 1024, 1024);
  EXPECT_NEAR(layout.pixels_per_metre, 618.0 / 108.0, 1e-9);
  EXPECT_NEAR(layout.plot_top, 60.0, 1e-9);
  EXPECT_NEAR(layout.plot_left, 64.0 + 103.0, 1e-9);
  ASSERT_TRUE(layout.profile.has_value());
  const ProfilePanel& panel = *layout.profile;
  EXPECT_NEAR(panel.left, 64.0, 1e-9);
  EXPECT_NEAR(panel.width, 824.0, 1e-9);
  EXPECT_NEAR(panel.top, 734.0, 1e-9);
  EXPECT_NEAR(panel.height, 170.0, 1e-9);
  // The path is 80 m level and 80 m up: 80 sqrt(2) m flown; the axis runs 2% past either end.
  const double flown = 80.0 * std::sqrt(2.0);
  EXPECT_NEAR(panel.distance_min, -0.02 * flown, 1e-9);
  EXPECT_NEAR(panel.distance_max, 1.02 * flown, 1e-9);
  // 10..90 m flown inside the 0..100 m band: the band, 8 m padding each side.
  EXPECT_NEAR(panel.altitude_min, -8.0, 1e-9);
  EXPECT_NEAR(panel.altitude_max, 108.0, 1e-9);
  EXPECT_NEAR(ProfileToPixel(panel, 0.0, 100.0).y(), 734.0 + 170.0 * 8.0 / 116.0, 1e-9);
  EXPECT_NEAR(ProfileToPixel(panel, flown, 0.0).x(), 64.0 + 824.0 * 1.02 / 1.04, 1e-9);

  // A flight above the ceiling widens the axis to take it in.
  LaneMission high = mission;
  high.result.trajectories[0].true_z[40] = 130.0;
  const MissionLayout widened = LayoutOf3d(high, 1024, 1024);
  EXPECT_NEAR(widened.profile->altitude_max, 130.0 + 0.08 * 130.0, 1e-9);

  // 2D: no panel, and the layout of the 2D form.
  LaneMission flat = mission;
  flat.scenario.dimensions = 2;
  EXPECT_FALSE(ComputeProfileExtent(flat.scenario, flat.result).has_value());
  const MissionLayout plane = LayoutOf3d(flat, 1024, 1024);
  EXPECT_FALSE(plane.profile.has_value());
  EXPECT_NEAR(plane.plot_top, 70.0, 1e-9);
  EXPECT_NEAR(plane.pixels_per_metre, 824.0 / 108.0, 1e-9);
}

TEST_F(MissionPngTest, ThreeDimensionalPathsTakeTheAltitudeColour) {
  const LaneMission mission = MakeClimbMission();
  RenderOptions options;
  options.show_gps = false;
  options.show_estimates = false;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout = LayoutOf3d(mission, options.width, options.height);
  // Midway between two points each segment has their mean altitude: 26.5 m near the start, 83.5 m
  // near the end, of the 0..100 m band.
  for (const double z : {26.5, 83.5}) {
    const Vec2 pixel = WorldToPixel(layout, {z, 50.0});  // x = z on this path
    EXPECT_TRUE(image.HasColourNear(pixel, 1, Viridis(z / 100.0))) << "altitude " << z;
    EXPECT_FALSE(image.HasColourNear(pixel, 1, kBlue)) << "the UAV's own colour on its path at " << z;
  }
  EXPECT_FALSE(image.HasColourNear(WorldToPixel(layout, {26.5, 50.0}), 1, Viridis(0.835)));
}

TEST_F(MissionPngTest, SidePanelDrawsTheProfileWhereItsAxesPutIt) {
  const LaneMission mission = MakeClimbMission();
  RenderOptions options;
  options.show_gps = false;
  options.show_estimates = false;
  const DecodedImage image = Render(mission, options);
  const MissionLayout layout = LayoutOf3d(mission, options.width, options.height);
  ASSERT_TRUE(layout.profile.has_value());
  const ProfilePanel& panel = *layout.profile;
  // A fraction f along: flown f 80 sqrt(2) m, at 10 + 80 f m; in the UAV's own colour.
  for (const double f : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    const double flown = f * 80.0 * std::sqrt(2.0);
    const double z = 10.0 + 80.0 * f;
    EXPECT_TRUE(image.HasColourNear(ProfileToPixel(panel, flown, z), 2, kBlue)) << "f = " << f;
    EXPECT_FALSE(image.HasColourNear(ProfileToPixel(panel, flown, z + 25.0), 2, kBlue)) << "f = " << f;
  }
  // The floor and the ceiling are lines across the panel, the band between them the area's colour.
  const Rgb outline{150, 156, 166};
  const Rgb area{245, 247, 250};
  for (const double x : {0.25, 0.75}) {
    const double flown = x * 80.0 * std::sqrt(2.0);
    EXPECT_TRUE(image.HasColourNear(ProfileToPixel(panel, flown, 0.0), 1, outline)) << "floor at " << x;
    EXPECT_TRUE(image.HasColourNear(ProfileToPixel(panel, flown, 100.0), 1, outline)) << "ceiling at " << x;
  }
  const Vec2 inside = ProfileToPixel(panel, 90.0, 25.0);  // off the path and the grid lines
  EXPECT_TRUE(Near(image.At(static_cast<int>(inside.x()), static_cast<int>(inside.y())), area, 0));
  // The colour bar right of the panel: the floor's colour at its bottom, the ceiling's at its top.
  const double bar_x = panel.left + panel.width + 27.0;  // 20 px off the panel, 14 px wide
  EXPECT_TRUE(image.HasColourNear({bar_x, ProfileToPixel(panel, 0.0, 2.0).y()}, 1, Viridis(0.0)));
  EXPECT_TRUE(image.HasColourNear({bar_x, ProfileToPixel(panel, 0.0, 98.0).y()}, 1, Viridis(1.0)));
}

TEST_F(MissionPngTest, SidePanelMarksACollisionOnBothLinesAtItsTime) {
  // The crossing flown level at 50 m: at t = 10 s each UAV has flown half of its 80 sqrt(2) m.
  for (const bool with_collision : {true, false}) {
    LaneMission mission = MakeCrossingMission(with_collision);
    mission.scenario.dimensions = 3;
    mission.scenario.altitude = AltitudeBand{0.0, 100.0};
    for (Trajectory& trajectory : mission.result.trajectories) {
      trajectory.true_z.assign(trajectory.true_pos.size(), 50.0);
    }
    for (CollisionEvent& collision : mission.result.collision_events) collision.z = 50.0;
    const DecodedImage image = Render(mission);
    const MissionLayout layout = LayoutOf3d(mission, 1024, 1024);
    const Vec2 meeting = ProfileToPixel(*layout.profile, 40.0 * std::sqrt(2.0), 50.0);
    EXPECT_EQ(image.HasColourNear(meeting, 8, kCollisionRed), with_collision);
  }
}

TEST_F(MissionPngTest, ThreeDimensionalMissionsRenderAtExtremeSizesAndWithoutABand) {
  LaneMission mission = MakeClimbMission();
  for (const auto& [width, height] : std::vector<std::pair<int, int>>{{16, 16}, {4096, 16}, {16, 1200}}) {
    RenderOptions options;
    options.width = width;
    options.height = height;
    const DecodedImage image = Render(mission, options);
    EXPECT_EQ(image.width, width);
    EXPECT_EQ(image.height, height);
  }
  mission.scenario.altitude.reset();
  mission.result.trajectories[0].true_z[3] = std::nan("");
  EXPECT_EQ(Render(mission).height, 1024);
}

TEST_F(MissionPngTest, ATwoDimensionalScenarioIgnoresAltitudeFields) {
  const LaneMission plain = MakeLaneMission();
  LaneMission stuffed = plain;
  stuffed.scenario.altitude = AltitudeBand{0.0, 100.0};
  for (UavSpec& uav : stuffed.scenario.uavs) uav.start_z = uav.target_z = 40.0;
  for (Trajectory& trajectory : stuffed.result.trajectories) trajectory.true_z.assign(trajectory.true_pos.size(), 70.0);
  const RenderOptions options;
  EXPECT_EQ(RenderMissionPng(plain.scenario, plain.result, options),
            RenderMissionPng(stuffed.scenario, stuffed.result, options));
  RenderOptions fleet;
  fleet.view = View::kFleet;
  EXPECT_EQ(RenderMissionPng(plain.scenario, plain.result, fleet),
            RenderMissionPng(stuffed.scenario, stuffed.result, fleet));
}

}  // namespace
}  // namespace ecaso::render
