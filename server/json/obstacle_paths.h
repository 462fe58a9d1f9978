// Which input path each of the engine's obstacles came from. Zones become obstacles after the
// scenario's own, so Validate's `obstacles[k]...` paths for them must be turned back into the
// zone's own ("zones.features[2].geometry.coordinates[0][1]") before the client sees them.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace ecaso::json {

/// One zone obstacle: its input path, and how the suffixes of its engine path map to its own
/// (".polygon" to ".geometry.coordinates[0]"). A suffix not listed maps to base + fallback.
struct ObstacleSource {
  std::string base;      ///< e.g. "zones.features[2]"
  std::string fallback;  ///< e.g. ".geometry[0]" for an ED-269 geometry
  std::vector<std::pair<std::string, std::string>> suffixes;  ///< engine suffix -> input suffix, longest match wins
};

/// `text` (a path or a message) with every `obstacles[k]<suffix>` at k >= own, a zone's, rewritten
/// to sources[k - own]'s path; the scenario's own obstacles keep theirs.
std::string InputPaths(const std::string& text, std::size_t own, const std::vector<ObstacleSource>& sources);

}  // namespace ecaso::json
