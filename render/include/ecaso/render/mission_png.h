// Offscreen-rendered picture of a flown mission, as PNG bytes.
//
// Drawn with OSMesa (llvmpipe, no display) into a 4x multisampled framebuffer, text from
// FreeType with DejaVu Sans, encoded with libpng. Geometry is in metres at a true aspect
// ratio; mission_layout.h documents how metres map to pixels.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"
#include "ecaso/validation.h"

#include <optional>
#include <string_view>
#include <vector>

namespace ecaso::render {

/// Light: white (255, 255, 255) around the area. Dark: (24, 26, 31) around the area.
enum class Background { kLight, kDark };

struct RenderOptions {
  int width = 1024;   ///< pixels, 16..4096
  int height = 1024;  ///< pixels, 16..4096
  bool show_gps = true;        ///< GPS fixes as faint dots
  bool show_estimates = true;  ///< filter estimates as a thin dashed line
  bool show_safety = false;    ///< lambda circles around the pair at the closest approach
  Background background = Background::kLight;
};

inline constexpr int kMinImageSide = 16;
inline constexpr int kMaxImageSide = 4096;

/// Every problem with the options, each naming its field by option name
/// ("width", "height", "background"). Empty means valid.
std::vector<ecaso::FieldError> ValidateRenderOptions(const RenderOptions& options);

/// The mission as PNG bytes (8-bit RGB, no timestamp: the same input gives the same bytes).
/// Thread-safe: each thread renders with its own reused GL context, so concurrent calls never
/// share GL or FreeType state.
/// Throws std::invalid_argument for options that ValidateRenderOptions rejects, and
/// std::runtime_error when the offscreen context or the font cannot be set up.
std::vector<unsigned char> RenderMissionPng(const ecaso::Scenario& scenario,
                                            const ecaso::MissionResult& result,
                                            const RenderOptions& options);

/// RenderMissionPng for options the caller has already put through ValidateRenderOptions (the
/// HTTP query parser does, and names the fields in its 422), so they are not checked twice.
std::vector<unsigned char> RenderValidatedMissionPng(const ecaso::Scenario& scenario,
                                                     const ecaso::MissionResult& result,
                                                     const RenderOptions& options);

/// "light" or "dark"; anything else is nullopt.
std::optional<Background> ParseBackground(std::string_view name);

/// The name ParseBackground accepts for a background: "light" or "dark".
const char* AsString(Background background);

}  // namespace ecaso::render
