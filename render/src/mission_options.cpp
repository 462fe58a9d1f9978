// Validation and parsing of the picture's options.
#include "ecaso/render/mission_png.h"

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
  return errors;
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
