// The one table of `ecaso serve` options: flag, help, default (the ServeConfig member's initial
// value) and range. The CLI registers its options from it and ValidateServeConfig checks a
// ServeConfig built in code against the same ranges, so a range is written once.
#pragma once

#include "http_service.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace ecaso::http {

struct ServeOption {
  std::string flag;
  std::string help;
  /// Registers the option on `command`, bound to its member of `config`, with its range check.
  std::function<void(CLI::App& command, ServeConfig& config)> add;
  /// The range problem of `config`'s value, naming the flag; nullopt when in range.
  std::function<std::optional<std::string>(const ServeConfig& config)> check;
};

const std::vector<ServeOption>& ServeOptions();

}  // namespace ecaso::http
