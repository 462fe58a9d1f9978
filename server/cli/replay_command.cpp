// ecaso replay LOG.jsonl [-o COMMANDS.jsonl]: feeds a recorded fix log through the same Session
// logic as POST /v1/sessions/{id}/steps and writes each step's answer as one JSON line.
#include "cli_io.h"
#include "commands.h"
#include "json_body.h"
#include "live_session.h"

#include <iostream>
#include <memory>
#include <sstream>

namespace ecaso::cli {
namespace {

struct ReplayOptions {
  std::string log_path;
  std::string output_path = "-";
  int max_uavs = 1024;
};

void PrintErrors(const std::string& where, const std::vector<FieldError>& errors) {
  for (const FieldError& e : errors) std::cerr << "error: " << where << ": " << e.message << "\n";
}

int Replay(const ReplayOptions& options) {
  std::string error;
  const std::optional<std::string> text = ReadInput(options.log_path, error);
  if (!text) {
    std::cerr << "error: " << error << "\n";
    return 2;
  }
  std::istringstream lines(*text);
  std::string line, output;
  int number = 0;
  std::unique_ptr<live::Session> session;
  while (std::getline(lines, line)) {
    ++number;
    const std::string where = options.log_path + ":" + std::to_string(number);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const http::JsonBody body = http::ParseJsonBody(line);
    if (!body.document) {
      PrintErrors(where, body.errors);
      return 2;
    }
    const nlohmann::json& document = *body.document;
    if (!session) {
      if (!document.is_object() || document.value("ecaso_fix_log", 0) != live::kFixLogVersion ||
          !document.contains("session")) {
        std::cerr << "error: " << where << ": the first line must be a fix log header {\"ecaso_fix_log\": "
                  << live::kFixLogVersion << ", \"session\": {...}}\n";
        return 2;
      }
      const live::SessionSpecParse spec = live::ParseSessionSpec(document["session"], options.max_uavs);
      if (!spec.spec) {
        PrintErrors(where + ": session", spec.errors);
        return 2;
      }
      session = std::make_unique<live::Session>("replay", *spec.spec, options.max_uavs);
      continue;
    }
    if (document.is_object() && document.contains("patch")) {
      const live::PatchAnswer patched = session->Patch(document["patch"]);
      if (!patched.errors.empty()) {
        PrintErrors(where + ": patch", patched.errors);
        return 2;
      }
      continue;
    }
    const live::StepAnswer answer = session->Step(document);
    if (answer.outcome != live::StepOutcome::kAnswered && answer.outcome != live::StepOutcome::kReplayed) {
      PrintErrors(where, answer.errors);
      return 2;
    }
    output += live::JsonLine(answer.document);
  }
  if (!session) {
    std::cerr << "error: " << options.log_path << ": empty log: no fix log header\n";
    return 2;
  }
  if (!WriteOutput(options.output_path, output, error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void RegisterReplayCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<ReplayOptions>();
  CLI::App* replay = app.add_subcommand(
      "replay", "Feed a recorded fix log (JSON lines, from run --record-fixes) through a live session; write the answers as JSON lines");
  replay->add_option("log", options->log_path, "Fix log (JSON lines), or - for stdin")->required();
  replay->add_option("-o,--output", options->output_path, "Answers, one JSON line per step, or - for stdout")
      ->capture_default_str();
  replay->callback([options, &exit_code] {
    try {
      exit_code = Replay(*options);
    } catch (const std::exception& e) {
      std::cerr << "internal error: " << e.what() << "\n";
      exit_code = 1;
    }
  });
}

}  // namespace ecaso::cli
