// The palette and the two themes.
#include "mission_theme.h"

#include "ecaso/render/altitude_view.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace ecaso::render {
namespace {

// Okabe & Ito (2008), "Color Universal Design": distinguishable under the common colour-vision
// deficiencies.
constexpr std::array<Rgba, 8> kOkabeIto = {{
    {0, 114, 178, 255},    // blue
    {230, 159, 0, 255},    // orange
    {0, 158, 115, 255},    // bluish green
    {204, 121, 167, 255},  // reddish purple
    {86, 180, 233, 255},   // sky blue
    {213, 94, 0, 255},     // vermillion
    {240, 228, 66, 255},   // yellow
    {0, 0, 0, 255},        // black
}};
constexpr Rgba kBlackOnDark = {224, 224, 224, 255};
constexpr Rgba kShadedBlack = {128, 128, 128, 255};
constexpr Rgba kShadedBlackOnDark = {150, 150, 150, 255};

// The collision red is not in the palette, and far from vermillion in green, so that a marker
// cannot be mistaken for a UAV.
const Theme kLight = {
    {255, 255, 255, 255}, {245, 247, 250, 255}, {222, 226, 232, 255}, {190, 195, 203, 255},
    {150, 156, 166, 255}, {28, 30, 36, 255},    {96, 102, 112, 255},  {255, 255, 255, 215},
    {228, 26, 28, 255},   {40, 40, 48, 255},    {90, 94, 104, 255},
    {184, 190, 201, 255}, {226, 220, 210, 255}, {122, 130, 144, 255}, {36, 40, 48, 255},
};
const Theme kDark = {
    {24, 26, 31, 255},    {33, 36, 43, 255},    {52, 57, 66, 255},   {78, 84, 95, 255},
    {120, 127, 140, 255}, {228, 230, 235, 255}, {150, 156, 168, 255}, {24, 26, 31, 215},
    {255, 64, 64, 255},   {235, 235, 240, 255}, {170, 175, 186, 255},
    {84, 91, 105, 255},   {58, 54, 50, 255},    {130, 138, 152, 255}, {232, 234, 238, 255},
};

}  // namespace

const Theme& ThemeFor(Background background) { return background == Background::kDark ? kDark : kLight; }

Rgba UavColour(std::size_t index, Background background) {
  const std::size_t hue = index % kOkabeIto.size();
  const bool shaded = (index / kOkabeIto.size()) % 2 == 1;
  const bool black = hue == kOkabeIto.size() - 1;
  const bool dark = background == Background::kDark;
  Rgba colour = (dark && black) ? kBlackOnDark : kOkabeIto[hue];
  if (!shaded) return colour;
  if (black) return dark ? kShadedBlackOnDark : kShadedBlack;
  const auto shade = [dark](std::uint8_t channel) {
    return static_cast<std::uint8_t>(dark ? (channel + 255 + 1) / 2 : (channel * 6 + 5) / 10);
  };
  colour.r = shade(colour.r);
  colour.g = shade(colour.g);
  colour.b = shade(colour.b);
  return colour;
}

Rgba AltitudeColour(double fraction) {
  const double f = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  const double position = f * static_cast<double>(kAltitudeStops.size() - 1);
  const std::size_t low = std::min(static_cast<std::size_t>(position), kAltitudeStops.size() - 2);
  const double t = position - static_cast<double>(low);
  const auto mix = [t](std::uint8_t a, std::uint8_t b) {
    return static_cast<std::uint8_t>(std::lround(a + (static_cast<double>(b) - a) * t));
  };
  const auto& a = kAltitudeStops[low];
  const auto& b = kAltitudeStops[low + 1];
  return {mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2]), 255};
}

}  // namespace ecaso::render
