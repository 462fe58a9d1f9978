// The caption under the mission picture: its facts as short phrases, in reading order. Public so
// that text front ends can print the same summary as the picture.
#pragma once

#include "ecaso/result.h"
#include "ecaso/scenario.h"

#include <string>
#include <vector>

namespace ecaso::render {

struct CaptionItem {
  std::string text;
  bool alert = false;  ///< drawn in the collision colour (collisions, unsafe paper variants)
};

/// eps, sigma, method (labelling the paper-only variants as the paper's), status, mission time,
/// extra distance, collisions and the safety distance.
std::vector<CaptionItem> BuildCaption(const Scenario& scenario, const MissionResult& result);

/// printf-style "%.*f" with -0 shown as 0.
std::string FormatFixed(double value, int decimals);
/// Up to `significant` significant digits, no trailing zeros ("0.01", "1", "2.5").
std::string FormatShort(double value, int significant = 3);

}  // namespace ecaso::render
