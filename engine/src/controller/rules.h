// Which of the controller's rules (docs/method.md, "Rules") run for a set of settings: each
// rule's switch, and the methods it serves.
#pragma once

#include "ecaso/controller.h"

#include <array>

namespace ecaso::internal {

using RuleSet = std::array<bool, kControllerRuleCount>;

RuleSet ActiveRules(const ControllerSettings& settings);

inline bool On(const RuleSet& rules, ControllerRule rule) { return rules[static_cast<std::size_t>(rule)]; }

}  // namespace ecaso::internal
