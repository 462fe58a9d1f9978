// A live session driven by hostile text: the input is a fix log without its header, one JSON
// document a line (the create document, then step bodies or {"patch": ...}), taken through the
// same Session logic as POST /v1/sessions and its steps, as `ecaso replay` does. Any crash,
// sanitizer report or broken invariant fails: a parse that yields both a spec and errors, an
// error without a message or with an unbounded one, and a commanded velocity that is not finite
// or is faster than its UAV's v_max.
#include "json_body.h"
#include "json_codec.h"
#include "live_session.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>

namespace {

// Small enough that every planner's step stays well inside libFuzzer's per-input timeout.
constexpr int kMaxUavs = 8;
constexpr double kStepTimeLimitS = 0.2;
constexpr int kMaxLines = 12;

void CheckErrors(const std::vector<ecaso::FieldError>& errors) {
  for (const ecaso::FieldError& error : errors) {
    if (error.message.empty()) __builtin_trap();
    // Messages quote input through Excerpt: nothing a client sends is echoed without bound.
    if (error.message.size() > 2048 || error.path.size() > 2048) __builtin_trap();
  }
}

std::map<std::string, double> SpeedLimits(const ecaso::live::Session& session) {
  std::map<std::string, double> limits;
  const ecaso::json::Document state = session.State();
  for (const auto& uav : state["uavs"]) limits[uav["id"].get<std::string>()] = uav["v_max"].get<double>();
  return limits;
}

void CheckAnswer(const ecaso::json::Document& answer, const std::map<std::string, double>& speed_limits) {
  for (const auto& command : answer["uavs"]) {
    const auto& velocity = command["velocity"];
    // The codec writes a non-finite number as null.
    if (!velocity[0].is_number() || !velocity[1].is_number()) __builtin_trap();
    const double speed = std::hypot(velocity[0].get<double>(), velocity[1].get<double>());
    const auto limit = speed_limits.find(command["id"].get<std::string>());
    if (limit == speed_limits.end() || !(speed <= limit->second * (1.0 + 1e-6) + 1e-9)) __builtin_trap();
  }
  (void)ecaso::json::Dump(answer);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  std::string line;
  std::unique_ptr<ecaso::live::Session> session;
  for (int count = 0; count < kMaxLines && std::getline(lines, line); ++count) {
    const ecaso::http::JsonBody body = ecaso::http::ParseJsonBody(line);
    CheckErrors(body.errors);
    if (!body.document) continue;
    const nlohmann::json& document = *body.document;
    if (!session) {
      ecaso::live::SessionSpecParse parsed = ecaso::live::ParseSessionSpec(document, kMaxUavs);
      if (parsed.spec.has_value() == !parsed.errors.empty()) __builtin_trap();
      CheckErrors(parsed.errors);
      if (!parsed.spec) return 0;
      std::optional<double>& limit = parsed.spec->settings.planner.step_time_limit;
      limit = std::min(limit.value_or(kStepTimeLimitS), kStepTimeLimitS);
      (void)ecaso::json::Dump(ecaso::live::SessionSpecToJson(*parsed.spec));
      session = std::make_unique<ecaso::live::Session>("fuzz", *parsed.spec, kMaxUavs);
      continue;
    }
    if (document.is_object() && document.contains("patch")) {
      CheckErrors(session->Patch(document["patch"]).errors);
      continue;
    }
    const std::map<std::string, double> speed_limits = SpeedLimits(*session);
    const ecaso::live::StepAnswer answer = session->Step(document);
    CheckErrors(answer.errors);
    const bool answered =
        answer.outcome == ecaso::live::StepOutcome::kAnswered || answer.outcome == ecaso::live::StepOutcome::kReplayed;
    if (answered != answer.errors.empty()) __builtin_trap();
    if (answered) CheckAnswer(answer.document, speed_limits);
  }
  if (session) (void)ecaso::json::Dump(session->State());
  return 0;
}
