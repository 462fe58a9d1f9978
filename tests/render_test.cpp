// The mission picture: options, layout, and facts about the pixels of hand-made missions,
// read back with libpng. Colours are the published Okabe-Ito values, not the renderer's table.
#include "ecaso/render/mission_caption.h"
#include "ecaso/render/mission_layout.h"
#include "ecaso/render/mission_png.h"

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

TEST_F(MissionPngTest, NonFinitePointsAreSkipped) {
  LaneMission mission = MakeLaneMission();
  mission.result.trajectories[1].true_pos[4] = Vec2(std::nan(""), 3.0);
  mission.result.trajectories[1].gps[2] = Vec2(INFINITY, 0.0);
  const DecodedImage image = Render(mission);
  EXPECT_EQ(image.height, 1024);
}

}  // namespace
}  // namespace ecaso::render
