// Request decoding for the HTTP service, kept free of sockets so it can be tested directly:
// the safety-distance body, the mission query string, content negotiation and base64.
#pragma once

#include "ecaso/chance.h"
#include "ecaso/render/mission_png.h"
#include "ecaso/validation.h"
#include "json_codec.h"

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ecaso::http {

/// Upper bound on sigma and d_th accepted by /v1/safety-distance, m. Far beyond any UAV, and it
/// keeps D^2 / s^2 inside the range where the noncentral chi-square root finder converges.
inline constexpr double kMaxSafetyInputMetres = 1e6;

struct SafetyDistanceRequest {
  double epsilon = 0.0;
  double sigma_a = 0.0;  ///< per-axis GPS sigma of the first UAV, m
  double sigma_b = 0.0;  ///< of the second, m
  double d_th = 0.0;     ///< r_a + r_b, m

  /// s = sqrt(sigma_a^2 + sigma_b^2), the per-axis sigma of the relative position.
  double SigmaRel() const;
};

struct SafetyDistanceParse {
  std::optional<SafetyDistanceRequest> request;  ///< set only when `errors` is empty
  std::vector<FieldError> errors;
};

/// {"epsilon": (0, 1), "sigma": number or [number, number], each in (0, 1e6], "d_th": (0, 1e6]}.
/// All three keys are required; any other key is an error.
SafetyDistanceParse ParseSafetyDistanceRequest(const nlohmann::json& document);

/// Computes lambda; a numerical failure of the root finder comes back as a field error, never as
/// an exception.
struct SafetyDistanceAnswer {
  std::optional<SafetyDistance> value;
  std::vector<FieldError> errors;
};
SafetyDistanceAnswer AnswerSafetyDistance(const SafetyDistanceRequest& request);

/// {"lambda", "sigma_rel", "p_at_zero", "has_root"}.
json::Document SafetyDistanceToJson(const SafetyDistance& value);

/// POST /v1/missions query parameters: include=image plus the render options.
struct MissionQuery {
  bool include_image = false;
  render::RenderOptions render;
};
struct MissionQueryParse {
  MissionQuery query;
  std::vector<FieldError> errors;  ///< unknown, repeated or malformed parameters, by name
};
MissionQueryParse ParseMissionQuery(const std::multimap<std::string, std::string>& params);

/// What the client's Accept header lets the mission endpoint answer with.
enum class MissionRepresentation { kJson, kPng, kNotAcceptable };
/// Absent or empty Accept means JSON. Among equal q-values an explicitly named type beats a
/// wildcard, and JSON beats PNG.
MissionRepresentation NegotiateMissionRepresentation(std::string_view accept);

/// True for application/json and any application/*+json, with or without parameters.
bool IsJsonMediaType(std::string_view content_type);

std::string Base64Encode(const std::vector<unsigned char>& bytes);

}  // namespace ecaso::http

namespace ecaso::http {

/// A request body read as JSON. Syntax errors are 400; numbers that overflow a double
/// (e.g. 1e999) are valid JSON grammar but not representable, so they are 422 naming the field.
struct JsonBody {
  std::optional<nlohmann::json> document;
  int status = 0;  ///< 400 or 422 when `document` is empty
  std::vector<FieldError> errors;
};
JsonBody ParseJsonBody(const std::string& text);

}  // namespace ecaso::http
