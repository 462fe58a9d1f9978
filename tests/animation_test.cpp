// The mission animation: frames from the steps, a GIF that giflib decodes to the asked size, and
// the close pair lit where the test's own trajectories put it.
#include "ecaso/render/mission_animation.h"
#include "ecaso/render/mission_layout.h"
#include "ecaso/render/fleet_view.h"

#include <gif_lib.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace ecaso::render {
namespace {

struct Reader {
  const std::vector<unsigned char>* bytes;
  std::size_t offset = 0;
};

int ReadFromVector(GifFileType* gif, GifByteType* data, int length) {
  auto* reader = static_cast<Reader*>(gif->UserData);
  const std::size_t left = reader->bytes->size() - reader->offset;
  const std::size_t n = std::min(left, static_cast<std::size_t>(length));
  std::memcpy(data, reader->bytes->data() + reader->offset, n);
  reader->offset += n;
  return static_cast<int>(n);
}

struct Rgb {
  int r, g, b;
};

struct Decoded {
  int width = 0, height = 0, frames = 0;
  std::vector<std::vector<Rgb>> pixels;  // per frame, top-down rows
  bool HasColourNear(int frame, double px, double py, int radius, const std::array<std::uint8_t, 3>& c) const {
    for (int y = static_cast<int>(py) - radius; y <= static_cast<int>(py) + radius; ++y) {
      for (int x = static_cast<int>(px) - radius; x <= static_cast<int>(px) + radius; ++x) {
        if (x < 0 || y < 0 || x >= width || y >= height) continue;
        const Rgb p = pixels[frame][static_cast<std::size_t>(y) * width + x];
        if (std::abs(p.r - c[0]) <= 8 && std::abs(p.g - c[1]) <= 8 && std::abs(p.b - c[2]) <= 8) return true;
      }
    }
    return false;
  }
};

Decoded Decode(const std::vector<unsigned char>& gif_bytes) {
  Reader reader{&gif_bytes};
  int error = 0;
  GifFileType* gif = DGifOpen(&reader, ReadFromVector, &error);
  Decoded out;
  if (gif == nullptr) {
    ADD_FAILURE() << GifErrorString(error);
    return out;
  }
  if (DGifSlurp(gif) != GIF_OK) {
    ADD_FAILURE() << GifErrorString(gif->Error);
    DGifCloseFile(gif, &error);
    return out;
  }
  out.width = gif->SWidth;
  out.height = gif->SHeight;
  out.frames = gif->ImageCount;
  // Each frame is drawn over the one before it: its transparent pixels keep what was there.
  std::vector<Rgb> frame(static_cast<std::size_t>(out.width) * out.height, Rgb{0, 0, 0});
  for (int k = 0; k < gif->ImageCount; ++k) {
    const SavedImage& image = gif->SavedImages[k];
    const ColorMapObject* map = image.ImageDesc.ColorMap != nullptr ? image.ImageDesc.ColorMap : gif->SColorMap;
    GraphicsControlBlock control{};
    control.TransparentColor = NO_TRANSPARENT_COLOR;
    DGifSavedExtensionToGCB(gif, k, &control);
    EXPECT_EQ(image.ImageDesc.Width, out.width);
    EXPECT_EQ(image.ImageDesc.Height, out.height);
    for (std::size_t i = 0; i < frame.size(); ++i) {
      const int index = image.RasterBits[i];
      if (index == control.TransparentColor) continue;
      const GifColorType c = map->Colors[index];
      frame[i] = {c.Red, c.Green, c.Blue};
    }
    out.pixels.push_back(frame);
  }
  DGifCloseFile(gif, &error);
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

// X and Y head-on, 1.5 m apart at step 10 around (20, 20.75): more than their bodies' 1 m, less
// than their required distance, which with sigma 1 m and eps 0.01 lies in (2, 10) m: at a mean
// distance of 2 m the density over the 1 m disc is at least exp(-9/4) / (4 pi), so the risk is
// over pi x that = 0.026 > 0.01; at 10 m it is below P(z_x <= 1) = Phi(-9 / sqrt 2) < 0.01.
// Z flies far off.
struct Mission {
  Scenario scenario;
  MissionResult result;
};
Mission MakeMission() {
  Mission m;
  m.scenario.area = Area{Vec2(0, 0), Vec2(40, 40)};
  const auto add = [&](const std::string& id, const Vec2& from, const Vec2& to) {
    UavSpec uav;
    uav.id = id;
    uav.start = from;
    uav.target = to;
    uav.sigma = 1.0;
    m.scenario.uavs.push_back(uav);
    m.result.trajectories.push_back(Line(id, from, to, 20));
  };
  add("X", {10, 20}, {30, 20});
  add("Y", {30, 21.5}, {10, 21.5});
  add("Z", {5, 35}, {35, 35});
  return m;
}

TEST(AnimationSteps, OneFramePerStepUpToTheCapThenSpreadEvenly) {
  const std::vector<std::size_t> all = AnimationSteps(101, 600);
  ASSERT_EQ(all.size(), 101u);
  for (std::size_t k = 0; k < all.size(); ++k) EXPECT_EQ(all[k], k);
  const std::vector<std::size_t> sampled = AnimationSteps(1001, 100);
  ASSERT_EQ(sampled.size(), 100u);
  EXPECT_EQ(sampled.front(), 0u);
  EXPECT_EQ(sampled.back(), 1000u);
  for (std::size_t k = 1; k < sampled.size(); ++k) {
    EXPECT_GT(sampled[k], sampled[k - 1]);
    EXPECT_LE(sampled[k] - sampled[k - 1], 11u);  // 1000 / 99 rounded
  }
}

TEST(MissionGif, DecodesToOneFramePerStepAtTheAskedSizeWithThePairLitAtItsStep) {
  const Mission m = MakeMission();
  AnimationOptions options;
  options.width = 320;
  options.height = 256;
  const std::vector<unsigned char> gif = RenderMissionGif(m.scenario, m.result, options);
  EXPECT_LE(gif.size(), AnimationByteBound(21, 320, 256));
  const Decoded decoded = Decode(gif);
  EXPECT_EQ(decoded.width, 320);
  EXPECT_EQ(decoded.height, 256);
  ASSERT_EQ(decoded.frames, 21);  // steps 0..20
  // Every frame, composed over the ones before, shows the light background (255, 255, 255) in its corner.
  for (int k = 0; k < decoded.frames; ++k) EXPECT_TRUE(decoded.HasColourNear(k, 1, 1, 0, {255, 255, 255})) << k;

  const MissionLayout layout = ComputeMissionLayout(ComputeWorldBox(m.scenario, m.result), 320, 256);
  const Vec2 meeting = WorldToPixel(layout, {20, 20.75});
  EXPECT_TRUE(decoded.HasColourNear(10, meeting.x(), meeting.y(), 2, kNearMissColour));
  // At step 5 they are 10.1 m apart: nothing near the meeting point nor at X is lit.
  EXPECT_FALSE(decoded.HasColourNear(5, meeting.x(), meeting.y(), 2, kNearMissColour));
  const Vec2 x5 = WorldToPixel(layout, {15, 20});
  EXPECT_FALSE(decoded.HasColourNear(5, x5.x(), x5.y(), 3, kNearMissColour));
}

TEST(MissionGif, FramesAreCappedAndBadOptionsNamed) {
  const Mission m = MakeMission();
  AnimationOptions options;
  options.width = options.height = 64;
  options.max_frames = 4;
  EXPECT_EQ(Decode(RenderMissionGif(m.scenario, m.result, options)).frames, 4);

  AnimationOptions bad;
  bad.max_frames = 0;
  bad.frame_ms = 1;
  bad.trail_steps = -1;
  bad.width = 5000;
  const std::vector<FieldError> errors = ValidateAnimationOptions(bad);
  std::vector<std::string> paths;
  for (const FieldError& e : errors) paths.push_back(e.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"width", "frames", "frame_ms", "trail"}));
  EXPECT_THROW(RenderMissionGif(m.scenario, m.result, bad), std::invalid_argument);
}

TEST(MissionGif, ThreeDimensionalMissionsLightOnlyPairsCloseInThreeDimensions) {
  // The same pair flown in 3D: level together it is lit at step 10; with Y 30 m higher it is not.
  for (const double y_altitude : {40.0, 70.0}) {
    Mission m = MakeMission();
    m.scenario.dimensions = 3;
    m.scenario.altitude = AltitudeBand{0.0, 100.0};
    for (Trajectory& trajectory : m.result.trajectories) {
      trajectory.true_z.assign(trajectory.true_pos.size(), trajectory.id == "Y" ? y_altitude : 40.0);
    }
    AnimationOptions options;
    options.width = 320;
    options.height = 256;
    const Decoded decoded = Decode(RenderMissionGif(m.scenario, m.result, options));
    ASSERT_EQ(decoded.frames, 21);
    const MissionLayout layout = ComputeMissionLayout(ComputeWorldBox(m.scenario, m.result), 320, 256);
    const Vec2 meeting = WorldToPixel(layout, {20, 20.75});
    EXPECT_EQ(decoded.HasColourNear(10, meeting.x(), meeting.y(), 2, kNearMissColour), y_altitude == 40.0)
        << "Y at " << y_altitude << " m";
  }
}

}  // namespace
}  // namespace ecaso::render
