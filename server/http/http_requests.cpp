#include "http_requests.h"

#include "json_bounded.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>

namespace ecaso::http {
namespace {

using Json = nlohmann::json;

std::string Got(const Json& value) { return json::Excerpt(value); }

// Reads a finite number at `path` within [low, high] (exclusive bounds where flagged).
std::optional<double> ReadBoundedNumber(const Json& value, const std::string& path, double low, bool low_open,
                                        double high, bool high_open, std::vector<FieldError>& errors) {
  if (!value.is_number()) {
    errors.push_back({path, path + " must be a number (got " + Got(value) + ")"});
    return std::nullopt;
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) {
    errors.push_back({path, path + " must be a finite number"});
    return std::nullopt;
  }
  const bool below = low_open ? !(x > low) : !(x >= low);
  const bool above = high_open ? !(x < high) : !(x <= high);
  if (below || above) {
    char range[96];
    std::snprintf(range, sizeof range, "%s%g, %g%s", low_open ? "(" : "[", low, high, high_open ? ")" : "]");
    errors.push_back({path, path + " must be in " + range + " (got " + Got(value) + ")"});
    return std::nullopt;
  }
  return x;
}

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

bool IsBoolText(const std::string& text, bool& value) {
  if (text == "true" || text == "1") return value = true, true;
  if (text == "false" || text == "0") return value = false, true;
  return false;
}

}  // namespace

double SafetyDistanceRequest::SigmaRel() const { return std::hypot(sigma_a, sigma_b); }

SafetyDistanceParse ParseSafetyDistanceRequest(const Json& document) {
  SafetyDistanceParse out;
  if (!document.is_object()) {
    out.errors.push_back({"", "the request body must be a JSON object (got " + std::string(document.type_name()) + ")"});
    return out;
  }
  for (const auto& [key, value] : document.items()) {
    if (key != "epsilon" && key != "sigma" && key != "d_th") {
      const std::string quoted = json::Excerpt(std::string_view(key));
      out.errors.push_back({quoted, "unknown key " + quoted + "; expected epsilon, sigma and d_th"});
    }
  }
  SafetyDistanceRequest request;
  bool complete = true;
  const auto require = [&](const char* key) -> const Json* {
    const auto it = document.find(key);
    if (it == document.end()) {
      out.errors.push_back({key, std::string(key) + " is required"});
      complete = false;
      return nullptr;
    }
    return &*it;
  };
  if (const Json* epsilon = require("epsilon")) {
    const auto value = ReadBoundedNumber(*epsilon, "epsilon", 0.0, true, 1.0, true, out.errors);
    complete = complete && value.has_value();
    request.epsilon = value.value_or(0.0);
  }
  if (const Json* sigma = require("sigma")) {
    if (sigma->is_array()) {
      if (sigma->size() != 2) {
        out.errors.push_back({"sigma", "sigma must be one number or an array of two (got " +
                                           std::to_string(sigma->size()) + " elements)"});
        complete = false;
      } else {
        const auto a = ReadBoundedNumber((*sigma)[0], "sigma[0]", 0.0, true, kMaxSafetyInputMetres, false, out.errors);
        const auto b = ReadBoundedNumber((*sigma)[1], "sigma[1]", 0.0, true, kMaxSafetyInputMetres, false, out.errors);
        complete = complete && a && b;
        request.sigma_a = a.value_or(0.0);
        request.sigma_b = b.value_or(0.0);
      }
    } else {
      const auto value = ReadBoundedNumber(*sigma, "sigma", 0.0, true, kMaxSafetyInputMetres, false, out.errors);
      complete = complete && value.has_value();
      request.sigma_a = request.sigma_b = value.value_or(0.0);
    }
  }
  if (const Json* d_th = require("d_th")) {
    const auto value = ReadBoundedNumber(*d_th, "d_th", 0.0, true, kMaxSafetyInputMetres, false, out.errors);
    complete = complete && value.has_value();
    request.d_th = value.value_or(0.0);
  }
  if (complete && out.errors.empty()) out.request = request;
  return out;
}

SafetyDistanceAnswer AnswerSafetyDistance(const SafetyDistanceRequest& request) {
  SafetyDistanceAnswer answer;
  const double sigma_rel = request.SigmaRel();
  try {
    SafetyDistance value = ComputeSafetyDistance(request.epsilon, sigma_rel, request.d_th);
    if (std::isfinite(value.lambda) && std::isfinite(value.p_at_zero) && std::isfinite(value.sigma_rel)) {
      answer.value = value;
      return answer;
    }
  } catch (const std::exception&) {
    // Boost's root finder gives up far outside the ratios a UAV fleet produces; say which inputs.
  }
  char message[200];
  std::snprintf(message, sizeof message,
                "no safety distance can be computed for d_th / sigma_rel = %g with epsilon = %g; "
                "the ratio or epsilon is too extreme",
                request.d_th / sigma_rel, request.epsilon);
  answer.errors.push_back({"sigma", message});
  answer.errors.push_back({"d_th", message});
  return answer;
}

json::Document SafetyDistanceToJson(const SafetyDistance& value) {
  json::Document out;
  out["lambda"] = json::Number(value.lambda);
  out["sigma_rel"] = json::Number(value.sigma_rel);
  out["p_at_zero"] = json::Number(value.p_at_zero);
  out["has_root"] = value.has_root;
  return out;
}

MissionQueryParse ParseMissionQuery(const std::multimap<std::string, std::string>& params) {
  MissionQueryParse out;
  auto& options = out.query.render;
  for (auto it = params.begin(); it != params.end(); it = params.upper_bound(it->first)) {
    const std::string& name = it->first;
    if (params.count(name) > 1) {
      out.errors.push_back({name, "query parameter " + name + " is given more than once"});
      continue;
    }
    const std::string& text = it->second;
    if (name == "include") {
      if (text == "image") out.query.include_image = true;
      else out.errors.push_back({name, "include must be \"image\" (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
    } else if (name == "width" || name == "height") {
      int& side = name == "width" ? options.width : options.height;
      const bool digits = !text.empty() && text.size() <= 6 &&
                          std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
      if (!digits) {
        out.errors.push_back({name, name + " must be an integer number of pixels in [" +
                                        std::to_string(render::kMinImageSide) + ", " +
                                        std::to_string(render::kMaxImageSide) + "] (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
      } else {
        side = std::stoi(text);
      }
    } else if (name == "show_gps" || name == "show_estimates" || name == "show_safety") {
      bool& flag = name == "show_gps" ? options.show_gps : name == "show_estimates" ? options.show_estimates
                                                                                    : options.show_safety;
      if (!IsBoolText(text, flag)) {
        out.errors.push_back({name, name + " must be true or false (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
      }
    } else if (name == "background") {
      if (const auto background = render::ParseBackground(text)) options.background = *background;
      else out.errors.push_back({name, "background must be \"light\" or \"dark\" (got \"" + json::Excerpt(std::string_view(text)) + "\")"});
    } else {
      const std::string quoted = json::Excerpt(std::string_view(name));
      out.errors.push_back({quoted, "unknown query parameter " + quoted +
                                      "; expected include, width, height, show_gps, show_estimates, "
                                      "show_safety or background"});
    }
  }
  // Range checks belong to the renderer; take its verdict only for fields that parsed.
  for (auto& error : render::ValidateRenderOptions(options)) {
    const bool already_named = std::any_of(out.errors.begin(), out.errors.end(),
                                           [&](const FieldError& e) { return e.path == error.path; });
    if (!already_named) out.errors.push_back(std::move(error));
  }
  return out;
}

MissionRepresentation NegotiateMissionRepresentation(std::string_view accept) {
  if (Trim(accept).empty()) return MissionRepresentation::kJson;
  const auto ranges = ParseAccept(accept);
  if (ranges.empty()) return MissionRepresentation::kJson;
  const auto [json_q, json_named] = Preference(ranges, "application/json");
  const auto [png_q, png_named] = Preference(ranges, "image/png");
  if (json_q <= 0.0 && png_q <= 0.0) return MissionRepresentation::kNotAcceptable;
  if (png_q > json_q) return MissionRepresentation::kPng;
  if (png_q == json_q && png_named && !json_named) return MissionRepresentation::kPng;
  return MissionRepresentation::kJson;
}

bool IsJsonMediaType(std::string_view content_type) {
  const std::string type = Lower(Trim(content_type.substr(0, content_type.find(';'))));
  if (type == "application/json") return true;
  return type.rfind("application/", 0) == 0 && type.size() > 17 && type.ends_with("+json");
}

std::string Base64Encode(const std::vector<unsigned char>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned triple = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += kAlphabet[(triple >> 6) & 63];
    out += kAlphabet[triple & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const unsigned triple = (bytes[i] << 16) | (two ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += two ? kAlphabet[(triple >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

JsonBody ParseJsonBody(const std::string& text) {
  JsonBody out;
  json::JsonParse parsed = json::ParseJsonBounded(text);
  out.document = std::move(parsed.document);
  if (!out.document) out.status = parsed.failure == json::JsonFailure::kMalformed ? 400 : 422;
  out.errors = std::move(parsed.errors);
  return out;
}

}  // namespace ecaso::http
