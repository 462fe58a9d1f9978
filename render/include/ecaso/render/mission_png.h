// Offscreen-rendered picture of a flown mission, as PNG bytes.
//
// Drawn with OSMesa (llvmpipe, no display) into a 4x multisampled framebuffer, text from
// FreeType with DejaVu Sans, encoded with libpng. Geometry is in metres at a true aspect
// ratio; mission_layout.h documents how metres map to pixels.
//
// Obstacle colours, light / dark background: fill (184, 190, 201) / (84, 91, 105), buffer band
// (226, 220, 210) / (58, 54, 50), names (36, 40, 48) / (232, 234, 238).
//
// Layers, bottom up: the area and grid; the obstacles (each grown by its buffer as a lighter
// band, then the obstacle itself filled, holes left open, and outlined), cut to the plot;
// GPS fixes, estimates, true paths; each waypoint as a diamond in its UAV's colour, with its
// pass tolerance as a thin ring when that ring is wider than the diamond; starts, targets and
// the rest; labels. An obstacle's name is written inside it when the text fits there, else,
// with at most 24 obstacles, beside it; names never cover other labels. The legend column
// (from 20 px right of the plot) ends with the scale bar (1, 2 or 5 times a power of ten, at
// most 100 px) at the plot's bottom, and, when geodetic, a north arrow (+y is north) above it,
// in the column's leftmost 24 px, 46 to 100 px above the plot's bottom (px at 1024, times s).
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"
#include "ecaso/validation.h"

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ecaso::render {

/// Light: white (255, 255, 255) around the area. Dark: (24, 26, 31) around the area.
enum class Background { kLight, kDark };

/// Detail: every UAV in its own colour with its markers and a legend entry (the paper's picture).
/// Fleet: see fleet_view.h. Auto: fleet from kFleetViewMinUavs UAVs on, or when a focus or a
/// window is given; detail otherwise.
enum class View { kAuto, kDetail, kFleet };

/// The fleet view takes over from this many UAVs on: beyond it the detail legend no longer
/// lists every UAV and one colour per UAV stops telling paths apart.
inline constexpr std::size_t kFleetViewMinUavs = 32;

struct RenderOptions {
  int width = 1024;   ///< pixels, 16..4096
  int height = 1024;  ///< pixels, 16..4096
  bool show_gps = true;        ///< GPS fixes as faint dots
  bool show_estimates = true;  ///< filter estimates as a thin dashed line
  bool show_safety = false;    ///< lambda circles around the pair at the closest approach
  Background background = Background::kLight;
  /// The scenario's positions came in as [lon, lat] (frame.origin) and are here in the local
  /// east-north metres: the picture adds a north arrow above the scale bar, and the scale bar
  /// reads in km from 1 km on. Set by the caller from the scenario's frame, not a user option.
  bool geodetic = false;
  View view = View::kAuto;
  /// Fleet view only: this UAV and its neighbours (those that came within 3 times their
  /// required distance of it) in colour, the rest faded. Empty: no focus.
  std::string focus;
  /// Fleet view only: the paths and conflicts between these times, s (t0 < t1).
  std::optional<std::array<double, 2>> window;
};

inline constexpr int kMinImageSide = 16;
inline constexpr std::size_t kMaxFocusLength = 256;
inline constexpr int kMaxImageSide = 4096;

/// Every problem with the options, each naming its field by option name
/// ("width", "height", "background", "view", "focus", "window"). Empty means valid.
std::vector<ecaso::FieldError> ValidateRenderOptions(const RenderOptions& options);

/// The checks that need the scenario: a focus must name one of its UAVs (field "focus").
std::vector<ecaso::FieldError> ValidateRenderOptionsFor(const ecaso::Scenario& scenario, const RenderOptions& options);

/// Whether these options draw the fleet view of this scenario.
bool UsesFleetView(const ecaso::Scenario& scenario, const RenderOptions& options);

/// "auto", "detail" or "fleet"; anything else is nullopt.
std::optional<View> ParseView(std::string_view name);
const char* AsString(View view);

/// "T0,T1" in seconds, finite, 0 <= T0 < T1; anything else is nullopt.
std::optional<std::array<double, 2>> ParseWindow(std::string_view text);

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
