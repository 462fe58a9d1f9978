// Validation and parsing of the picture's options.
#include "ecaso/render/mission_png.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

namespace ecaso::render {
namespace {

void CheckSide(const char* field, int value, std::vector<FieldError>& errors) {
  if (value >= kMinImageSide && value <= kMaxImageSide) return;
  errors.push_back({field, std::string(field) + " must be in [" + std::to_string(kMinImageSide) + ", " +
                               std::to_string(kMaxImageSide) + "] pixels (got " + std::to_string(value) + ")"});
}

}  // namespace

std::vector<FieldError> ValidateRenderOptions(const RenderOptions& options) {
  std::vector<FieldError> errors;
  CheckSide("width", options.width, errors);
  CheckSide("height", options.height, errors);
  if (options.background != Background::kLight && options.background != Background::kDark) {
    errors.push_back({"background", "background must be \"light\" or \"dark\" (got " +
                                        std::to_string(static_cast<int>(options.background)) + ")"});
  }
  if (options.view != View::kAuto && options.view != View::kDetail && options.view != View::kFleet) {
    errors.push_back({"view", "view must be \"auto\", \"detail\" or \"fleet\" (got " +
                                  std::to_string(static_cast<int>(options.view)) + ")"});
  }
  const bool focused = !options.focus.empty() || options.window.has_value();
  if (focused && options.view == View::kDetail) {
    errors.push_back({options.focus.empty() ? "window" : "focus",
                      std::string(options.focus.empty() ? "window" : "focus") +
                          " applies to the fleet view; use view fleet or auto, not detail"});
  }
  if (options.focus.size() > kMaxFocusLength) {
    errors.push_back({"focus", "focus must be a UAV id of at most " + std::to_string(kMaxFocusLength) + " bytes"});
  }
  if (options.window) {
    const auto [t0, t1] = *options.window;
    if (!std::isfinite(t0) || !std::isfinite(t1) || t0 < 0.0 || !(t0 < t1)) {
      errors.push_back({"window", "window must be two finite times T0,T1 in seconds with 0 <= T0 < T1"});
    }
  }
  return errors;
}

std::vector<FieldError> ValidateRenderOptionsFor(const Scenario& scenario, const RenderOptions& options) {
  std::vector<FieldError> errors;
  if (options.focus.empty()) return errors;
  const bool known = std::any_of(scenario.uavs.begin(), scenario.uavs.end(),
                                 [&](const UavSpec& uav) { return uav.id == options.focus; });
  if (!known) errors.push_back({"focus", "focus must name a UAV of the scenario (no UAV has id \"" + options.focus + "\")"});
  return errors;
}

bool UsesFleetView(const Scenario& scenario, const RenderOptions& options) {
  switch (options.view) {
    case View::kDetail: return false;
    case View::kFleet: return true;
    case View::kAuto: break;
  }
  return scenario.uavs.size() >= kFleetViewMinUavs || !options.focus.empty() || options.window.has_value();
}

std::optional<View> ParseView(std::string_view name) {
  if (name == "auto") return View::kAuto;
  if (name == "detail") return View::kDetail;
  if (name == "fleet") return View::kFleet;
  return std::nullopt;
}

const char* AsString(View view) {
  switch (view) {
    case View::kDetail: return "detail";
    case View::kFleet: return "fleet";
    case View::kAuto: break;
  }
  return "auto";
}

std::optional<std::array<double, 2>> ParseWindow(std::string_view text) {
  const std::size_t comma = text.find(',');
  if (comma == std::string_view::npos) return std::nullopt;
  std::array<double, 2> window{};
  const std::array<std::string_view, 2> parts = {text.substr(0, comma), text.substr(comma + 1)};
  for (std::size_t k = 0; k < 2; ++k) {
    const std::string_view part = parts[k];
    if (part.empty()) return std::nullopt;
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), window[k]);
    if (error != std::errc() || end != part.data() + part.size()) return std::nullopt;
  }
  if (!std::isfinite(window[0]) || !std::isfinite(window[1]) || window[0] < 0.0 || !(window[0] < window[1])) {
    return std::nullopt;
  }
  return window;
}

std::optional<Background> ParseBackground(std::string_view name) {
  if (name == "light") return Background::kLight;
  if (name == "dark") return Background::kDark;
  return std::nullopt;
}

const char* AsString(Background background) {
  return background == Background::kDark ? "dark" : "light";
}

}  // namespace ecaso::render
