// RenderMissionGif: frames from the OSMesa canvas, mapped to a fixed palette, encoded by giflib.
#include "ecaso/render/mission_animation.h"

#include "ecaso/render/fleet_view.h"
#include "ecaso/render/mission_layout.h"
#include "mission_canvas.h"
#include "mission_scene.h"
#include "mission_theme.h"
#include "render_workspace.h"

#include <gif_lib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace ecaso::render {
namespace {

using Palette = std::array<GifColorType, 256>;

constexpr int kCubeLevels = 6;
constexpr int kTransparentIndex = 255;
constexpr std::size_t kMaxFramePairs = 20000;  // 6 x 6 x 6 = 216 entries; the other 40 are the picture's own colours

int CubeIndex(int r, int g, int b) {
  const auto level = [](int c) { return (c * (kCubeLevels - 1) + 127) / 255; };
  return (level(r) * kCubeLevels + level(g)) * kCubeLevels + level(b);
}

/// The cube, then the theme's colours, the near-miss orange, the incursion purple, the ramp and
/// the UAV palette, as far as they fit.
Palette MakePalette(Background background, int& used) {
  Palette palette{};
  used = 0;
  // The last entry stays free: it is the transparent "as the frame before" colour.
  const auto add = [&](const Rgba& c) {
    if (used >= 255) return;
    for (int k = 0; k < used; ++k) {
      if (palette[k].Red == c.r && palette[k].Green == c.g && palette[k].Blue == c.b) return;
    }
    palette[used++] = GifColorType{c.r, c.g, c.b};
  };
  for (int r = 0; r < kCubeLevels; ++r) {
    for (int g = 0; g < kCubeLevels; ++g) {
      for (int b = 0; b < kCubeLevels; ++b) {
        palette[used++] = GifColorType{static_cast<GifByteType>(r * 51), static_cast<GifByteType>(g * 51),
                                       static_cast<GifByteType>(b * 51)};
      }
    }
  }
  const Theme& theme = ThemeFor(background);
  for (const Rgba& c : {theme.background, theme.area_fill, theme.grid, theme.frame, theme.area_outline, theme.text,
                        theme.muted_text, theme.collision, theme.obstacle_fill, theme.obstacle_buffer,
                        theme.obstacle_outline, theme.obstacle_text}) {
    add(c);
  }
  add({kNearMissColour[0], kNearMissColour[1], kNearMissColour[2], 255});
  const bool dark = background == Background::kDark;
  const Rgba low = dark ? Rgba{62, 74, 94, 255} : Rgba{kFleetRampLow[0], kFleetRampLow[1], kFleetRampLow[2], 255};
  const Rgba high = dark ? Rgba{158, 218, 255, 255} : Rgba{kFleetRampHigh[0], kFleetRampHigh[1], kFleetRampHigh[2], 255};
  for (int k = 0; k <= 8; ++k) {
    const auto mix = [k](std::uint8_t a, std::uint8_t b) {
      return static_cast<std::uint8_t>(std::lround(a + (static_cast<double>(b) - a) * k / 8.0));
    };
    add({mix(low.r, high.r), mix(low.g, high.g), mix(low.b, high.b), 255});
  }
  for (std::size_t k = 0; k < 16; ++k) add(UavColour(k, background));
  return palette;
}

/// Nearest palette entry of every 6-bit-per-channel colour: the cube's own entry, unless one of the
/// extra colours is nearer.
std::vector<GifByteType> MakeLookup(const Palette& palette, int used) {
  std::vector<GifByteType> lookup(std::size_t{1} << 18);
  for (int r6 = 0; r6 < 64; ++r6) {
    for (int g6 = 0; g6 < 64; ++g6) {
      for (int b6 = 0; b6 < 64; ++b6) {
        const int r = r6 * 4 + 2, g = g6 * 4 + 2, b = b6 * 4 + 2;
        int best = CubeIndex(r, g, b);
        const auto distance = [&](int k) {
          const int dr = palette[k].Red - r, dg = palette[k].Green - g, db = palette[k].Blue - b;
          return dr * dr + dg * dg + db * db;
        };
        int best_distance = distance(best);
        for (int k = kCubeLevels * kCubeLevels * kCubeLevels; k < used; ++k) {
          if (const int d = distance(k); d < best_distance) {
            best = k;
            best_distance = d;
          }
        }
        lookup[(static_cast<std::size_t>(r6) << 12) | (static_cast<std::size_t>(g6) << 6) | b6] =
            static_cast<GifByteType>(best);
      }
    }
  }
  return lookup;
}

int WriteToVector(GifFileType* gif, const GifByteType* data, int length) {
  auto* out = static_cast<std::vector<unsigned char>*>(gif->UserData);
  out->insert(out->end(), data, data + length);
  return length;
}

void Check(int status, GifFileType* gif, const char* what) {
  if (status == GIF_OK) return;
  throw std::runtime_error(std::string("giflib: ") + what + ": " + GifErrorString(gif->Error));
}

struct GifCloser {
  GifFileType* gif = nullptr;
  ~GifCloser() {
    if (gif != nullptr) EGifCloseFile(gif, nullptr);
  }
};

void CheckSide(const char* field, int value, std::vector<FieldError>& errors) {
  if (value >= kMinImageSide && value <= kMaxAnimationSide) return;
  errors.push_back({field, std::string(field) + " must be in [" + std::to_string(kMinImageSide) + ", " +
                               std::to_string(kMaxAnimationSide) + "] pixels for an animation (got " +
                               std::to_string(value) + ")"});
}

}  // namespace

std::vector<FieldError> ValidateAnimationOptions(const AnimationOptions& options) {
  std::vector<FieldError> errors;
  CheckSide("width", options.width, errors);
  CheckSide("height", options.height, errors);
  if (options.background != Background::kLight && options.background != Background::kDark) {
    errors.push_back({"background", "background must be \"light\" or \"dark\""});
  }
  if (options.max_frames < 1 || options.max_frames > kMaxAnimationFrames) {
    errors.push_back({"frames", "frames must be in [1, " + std::to_string(kMaxAnimationFrames) + "] (got " +
                                    std::to_string(options.max_frames) + ")"});
  }
  if (options.frame_ms < kMinFrameMs || options.frame_ms > kMaxFrameMs) {
    errors.push_back({"frame_ms", "frame_ms must be in [" + std::to_string(kMinFrameMs) + ", " +
                                      std::to_string(kMaxFrameMs) + "] ms (got " + std::to_string(options.frame_ms) +
                                      ")"});
  }
  if (options.trail_steps < 0 || options.trail_steps > kMaxTrailSteps) {
    errors.push_back({"trail", "trail must be in [0, " + std::to_string(kMaxTrailSteps) + "] steps (got " +
                                   std::to_string(options.trail_steps) + ")"});
  }
  return errors;
}

std::vector<std::size_t> AnimationSteps(std::size_t points, int max_frames) {
  std::vector<std::size_t> steps;
  if (points == 0 || max_frames < 1) return steps;
  const auto frames = std::min(points, static_cast<std::size_t>(max_frames));
  if (frames == 1) return {0};
  for (std::size_t k = 0; k < frames; ++k) {
    steps.push_back(static_cast<std::size_t>(
        std::llround(static_cast<double>(k) * static_cast<double>(points - 1) / static_cast<double>(frames - 1))));
  }
  return steps;
}

std::uint64_t AnimationByteBound(std::size_t frames, int width, int height) {
  const std::uint64_t pixels = static_cast<std::uint64_t>(std::max(width, 0)) * static_cast<std::uint64_t>(std::max(height, 0));
  const std::uint64_t lzw = (pixels * 12 + 7) / 8 + 4;
  const std::uint64_t per_frame = lzw + lzw / 255 + 1 + 8 + 10 + 1;
  return 13 + 768 + 19 + 1 + static_cast<std::uint64_t>(frames) * per_frame;
}

std::vector<unsigned char> RenderMissionGif(const Scenario& scenario, const MissionResult& result,
                                            const AnimationOptions& options) {
  std::vector<FieldError> errors = ValidateAnimationOptions(options);
  if (!errors.empty()) {
    std::string message = "invalid animation options:";
    for (const FieldError& error : errors) message += " " + error.message + ";";
    message.pop_back();
    throw std::invalid_argument(message);
  }
  std::size_t points = 0;
  for (const Trajectory& trajectory : result.trajectories) points = std::max(points, trajectory.true_pos.size());
  std::vector<std::size_t> steps = AnimationSteps(points, options.max_frames);
  if (steps.empty()) steps.push_back(0);

  // The close pairs of every drawn step, found once for the whole mission.
  std::vector<std::vector<FramePair>> close(points == 0 ? 1 : points);
  std::vector<std::size_t> near_misses_by_step(close.size(), 0);
  {
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> last_step;
    ForEachClosePair(scenario, result, [&](std::size_t step, std::size_t a, std::size_t b, double distance, double required) {
      // Bounded per frame: a pile-up is lit by its first pairs, and counted by the episodes below.
      if (close[step].size() < kMaxFramePairs) close[step].push_back({a, b, distance, required});
      const auto [it, inserted] = last_step.try_emplace({a, b}, step);
      if (inserted || it->second + 1 != step) ++near_misses_by_step[step];
      it->second = step;
    });
    for (std::size_t k = 1; k < near_misses_by_step.size(); ++k) near_misses_by_step[k] += near_misses_by_step[k - 1];
  }

  RenderOptions render;
  render.width = options.width;
  render.height = options.height;
  render.background = options.background;
  render.geodetic = options.geodetic;
  render.show_gps = false;
  render.show_estimates = false;
  const MissionLayout layout = ComputeMissionLayout(ComputeWorldBox(scenario, result), options.width, options.height);

  int used = 0;
  const Palette palette = MakePalette(options.background, used);
  const std::vector<GifByteType> lookup = MakeLookup(palette, used);

  std::vector<unsigned char> out;
  int error = 0;
  GifCloser closer{EGifOpen(&out, WriteToVector, &error)};
  if (closer.gif == nullptr) throw std::runtime_error(std::string("giflib: cannot open: ") + GifErrorString(error));
  GifFileType* gif = closer.gif;
  EGifSetGifVersion(gif, true);
  ColorMapObject* map = GifMakeMapObject(256, palette.data());
  if (map == nullptr) throw std::runtime_error("giflib: cannot make the colour map");
  const int screen = EGifPutScreenDesc(gif, options.width, options.height, 8, 0, map);
  GifFreeMapObject(map);
  Check(screen, gif, "screen descriptor");
  // Loop forever (the NETSCAPE2.0 application extension).
  Check(EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE), gif, "loop extension");
  Check(EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0"), gif, "loop extension");
  const GifByteType loop[3] = {1, 0, 0};
  Check(EGifPutExtensionBlock(gif, 3, loop), gif, "loop extension");
  Check(EGifPutExtensionTrailer(gif), gif, "loop extension");

  GraphicsControlBlock control{};
  control.DisposalMode = DISPOSE_DO_NOT;
  control.UserInputFlag = false;
  control.DelayTime = std::max(2, (options.frame_ms + 5) / 10);
  // Later frames leave the pixels that did not change transparent over the frame before them:
  // long runs of one index, which LZW packs into a few codes.
  const auto transparent = static_cast<GifByteType>(kTransparentIndex);
  control.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType first_control[4];
  EGifGCBToExtension(&control, first_control);
  control.TransparentColor = kTransparentIndex;
  GifByteType later_control[4];
  EGifGCBToExtension(&control, later_control);
  std::vector<GifByteType> previous(static_cast<std::size_t>(options.width) * options.height);
  bool first = true;

  RenderWorkspace& workspace = WorkspaceForThisThread();
  std::vector<GifByteType> row(static_cast<std::size_t>(options.width));
  for (const std::size_t step : steps) {
    FrameState frame;
    frame.step = step;
    frame.last_step = points == 0 ? 0 : points - 1;
    frame.t = static_cast<double>(step) * scenario.tau;
    for (const Trajectory& trajectory : result.trajectories) {
      if (step < trajectory.t.size()) {
        frame.t = trajectory.t[step];
        break;
      }
    }
    frame.trail_steps = options.trail_steps;
    frame.tau = scenario.tau;
    frame.close = close[std::min(step, close.size() - 1)];
    frame.near_misses_so_far = near_misses_by_step[std::min(step, near_misses_by_step.size() - 1)];
    workspace.gl.BeginFrame(options.width, options.height);
    {
      Canvas canvas(workspace.fonts, options.width, options.height);
      PaintAnimationFrame(canvas, scenario, result, render, layout, frame);
      canvas.Flush();
    }
    workspace.gl.EndFrame(workspace.pixels);

    Check(EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, first ? first_control : later_control), gif,
          "frame control");
    Check(EGifPutImageDesc(gif, 0, 0, options.width, options.height, false, nullptr), gif, "frame descriptor");
    for (int y = 0; y < options.height; ++y) {
      // GL rows run bottom-up.
      const std::uint8_t* source =
          workspace.pixels.data() + static_cast<std::size_t>(options.height - 1 - y) * options.width * 4;
      for (int x = 0; x < options.width; ++x) {
        const std::uint8_t* p = source + static_cast<std::size_t>(x) * 4;
        const GifByteType index =
            lookup[(static_cast<std::size_t>(p[0] >> 2) << 12) | (static_cast<std::size_t>(p[1] >> 2) << 6) | (p[2] >> 2)];
        GifByteType& before = previous[static_cast<std::size_t>(y) * options.width + x];
        row[x] = !first && index == before ? transparent : index;
        before = index;
      }
      Check(EGifPutLine(gif, row.data(), options.width), gif, "frame pixels");
    }
    first = false;
  }
  TrimWorkspace(workspace);
  const int closed = EGifCloseFile(gif, &error);
  closer.gif = nullptr;
  if (closed != GIF_OK) throw std::runtime_error(std::string("giflib: cannot finish: ") + GifErrorString(error));
  return out;
}

}  // namespace ecaso::render
