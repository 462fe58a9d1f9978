// POST /v1/safety-distance body -> request -> lambda -> response JSON, as the handler does it.
// A numerical failure must come back as field errors; an answer must be finite.
#include "json_body.h"
#include "safety_distance_request.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ecaso::http;
  const JsonBody body = ParseJsonBody(std::string(reinterpret_cast<const char*>(data), size));
  if (!body.document) {
    if (body.errors.empty() || (body.status != 400 && body.status != 422)) __builtin_trap();
    return 0;
  }
  const SafetyDistanceParse parsed = ParseSafetyDistanceRequest(*body.document);
  if (!parsed.request) {
    if (parsed.errors.empty()) __builtin_trap();
    return 0;
  }
  const SafetyDistanceAnswer answer = AnswerSafetyDistance(*parsed.request);
  if (!answer.value) {
    if (answer.errors.empty()) __builtin_trap();
    return 0;
  }
  const ecaso::SafetyDistance& value = *answer.value;
  if (!std::isfinite(value.lambda) || value.lambda < 0.0 || !(value.p_at_zero >= 0.0 && value.p_at_zero <= 1.0))
    __builtin_trap();
  (void)ecaso::json::Dump(SafetyDistanceToJson(value));
  return 0;
}
