#include "safety_distance_request.h"

#include "json_bounded.h"

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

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

}  // namespace ecaso::http
