#include "content_negotiation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace ecaso::http {
namespace {

struct MediaRange {
  std::string type;  // lower case, no parameters, e.g. "image/png", "image/*", "*/*"
  double q = 1.0;
};

std::string Trim(std::string_view text) {
  std::size_t begin = 0, end = text.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(text[begin]))) ++begin;
  while (end > begin && std::isspace(static_cast<unsigned char>(text[end - 1]))) --end;
  return std::string(text.substr(begin, end - begin));
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

std::vector<MediaRange> ParseAccept(std::string_view accept) {
  std::vector<MediaRange> ranges;
  std::size_t start = 0;
  while (start <= accept.size()) {
    const std::size_t comma = std::min(accept.find(',', start), accept.size());
    const std::string_view item = accept.substr(start, comma - start);
    start = comma + 1;
    const std::size_t semicolon = item.find(';');
    MediaRange range{Lower(Trim(item.substr(0, semicolon))), 1.0};
    if (range.type.empty()) continue;
    std::size_t parameter_start = semicolon;
    while (parameter_start != std::string_view::npos && parameter_start < item.size()) {
      const std::size_t next = item.find(';', parameter_start + 1);
      const std::string parameter = Lower(Trim(item.substr(parameter_start + 1, next - parameter_start - 1)));
      if (parameter.rfind("q=", 0) == 0) {
        char* end = nullptr;
        const double q = std::strtod(parameter.c_str() + 2, &end);
        range.q = (end != parameter.c_str() + 2 && std::isfinite(q)) ? std::clamp(q, 0.0, 1.0) : 0.0;
      }
      parameter_start = next;
    }
    ranges.push_back(std::move(range));
  }
  return ranges;
}

// q-value the client gives `type` ("application/json"), and whether it named it explicitly.
std::pair<double, bool> Preference(const std::vector<MediaRange>& ranges, const std::string& type) {
  const std::string major = type.substr(0, type.find('/'));
  double best_q = -1.0;
  int best_specificity = -1;
  for (const auto& range : ranges) {
    int specificity = -1;
    if (range.type == type) specificity = 2;
    else if (range.type == major + "/*") specificity = 1;
    else if (range.type == "*/*") specificity = 0;
    // The most specific matching range decides (RFC 9110 section 12.5.1).
    if (specificity > best_specificity) {
      best_specificity = specificity;
      best_q = range.q;
    }
  }
  return {best_specificity < 0 ? 0.0 : best_q, best_specificity == 2};
}

}  // namespace

MissionRepresentation NegotiateMissionRepresentation(std::string_view accept) {
  if (Trim(accept).empty()) return MissionRepresentation::kJson;
  const auto ranges = ParseAccept(accept);
  if (ranges.empty()) return MissionRepresentation::kJson;
  // In order of preference among equals: the first of the best (q, named) wins.
  const std::pair<MissionRepresentation, std::pair<double, bool>> offers[] = {
      {MissionRepresentation::kJson, Preference(ranges, "application/json")},
      {MissionRepresentation::kPng, Preference(ranges, "image/png")},
      {MissionRepresentation::kGeoJson, Preference(ranges, "application/geo+json")},
      {MissionRepresentation::kGif, Preference(ranges, "image/gif")},
      {MissionRepresentation::kHtml, Preference(ranges, "text/html")}};
  const auto* best = &offers[0];
  for (const auto& offer : offers)
    if (offer.second.first > best->second.first ||
        (offer.second.first == best->second.first && offer.second.second && !best->second.second))
      best = &offer;
  if (best->second.first <= 0.0) return MissionRepresentation::kNotAcceptable;
  return best->first;
}

bool IsJsonMediaType(std::string_view content_type) {
  const std::string type = Lower(Trim(content_type.substr(0, content_type.find(';'))));
  if (type == "application/json") return true;
  return type.rfind("application/", 0) == 0 && type.size() > 17 && type.ends_with("+json");
}

}  // namespace ecaso::http
