#include "obstacle_paths.h"

#include <cctype>

namespace ecaso::json {

std::string InputPaths(const std::string& text, std::size_t own, const std::vector<ObstacleSource>& sources) {
  static const std::string kKey = "obstacles[";
  std::string out;
  std::size_t from = 0;
  for (std::size_t at = text.find(kKey); at != std::string::npos; at = text.find(kKey, from)) {
    out.append(text, from, at - from);
    from = at;
    std::size_t end = at + kKey.size();
    std::size_t k = 0;
    bool digits = false;
    while (end < text.size() && text[end] >= '0' && text[end] <= '9' && k < sources.size() + own) {
      k = k * 10 + static_cast<std::size_t>(text[end++] - '0');
      digits = true;
    }
    const bool word_start = at == 0 || !(std::isalnum(static_cast<unsigned char>(text[at - 1])) || text[at - 1] == '_');
    if (!digits || end >= text.size() || text[end] != ']' || !word_start || k < own || k - own >= sources.size()) {
      out.append(kKey);
      from = at + kKey.size();
      continue;
    }
    ++end;
    const ObstacleSource& source = sources[k - own];
    std::string replacement = source.base + source.fallback;
    std::size_t longest = 0;
    for (const auto& [engine, input] : source.suffixes) {
      if (engine.size() <= longest || text.compare(end, engine.size(), engine) != 0) continue;
      const std::size_t next = end + engine.size();
      if (next < text.size() && (std::isalnum(static_cast<unsigned char>(text[next])) || text[next] == '_')) continue;
      longest = engine.size();
      replacement = source.base + input;
    }
    out += replacement;
    from = end + longest;
  }
  out.append(text, from, std::string::npos);
  return out;
}

}  // namespace ecaso::json
