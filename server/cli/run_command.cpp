// ecaso run SCENARIO.json [-o RESULT.json] [--format json|geojson] [--method M] [--seed N] [--png PATH]
//           [--record-fixes LOG.jsonl] [--max-output BYTES]
#include "cli_io.h"
#include "commands.h"
#include "ecaso/enum_names.h"
#include "ecaso/mission.h"
#include "ecaso/render/mission_png.h"
#include "integer_option.h"
#include "json_bounded.h"
#include "json_codec.h"
#include "live_session.h"
#include "mission_summary.h"
#include "result_size.h"

#include <cstdint>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>

namespace ecaso::cli {
namespace {

struct RunOptions {
  std::string scenario_path;
  std::string output_path;
  std::string format = "json";
  std::string method;
  std::optional<std::uint64_t> seed;
  std::string png_path;
  std::string record_fixes_path;
  std::uint64_t max_output_bytes = json::kDefaultMaxOutputBytes;
};

int Run(const RunOptions& options) {
  std::string error;
  const std::optional<std::string> text = ReadInput(options.scenario_path, error);
  if (!text) {
    std::cerr << "error: " << error << "\n";
    return 2;
  }
  // Command-line overrides act on the document, so they pass the same checks as the file.
  nlohmann::json overrides = nlohmann::json::object();
  if (!options.method.empty()) overrides["planner"]["method"] = options.method;
  if (options.seed) overrides["seed"] = *options.seed;
  json::ScenarioParse parse = json::ParseScenarioText(*text, {}, overrides);
  if (parse.json_failure != json::JsonFailure::kNone) {
    for (const FieldError& e : parse.errors) std::cerr << "error: " << options.scenario_path << ": " << e.message << "\n";
    return 2;
  }
  if (parse.scenario) {
    // The PNG is drawn from the same result, so --png keeps the trajectories in memory; the file
    // itself is not capped.
    Scenario sized = *parse.scenario;
    if (options.format == "geojson") sized.output = OutputSettings{true, false};  // the true paths, always
    parse.errors = json::CheckResultSize(sized, options.max_output_bytes, "--max-output", 0, !options.png_path.empty());
    if (!parse.errors.empty()) parse.scenario.reset();
  }
  if (!parse.scenario) {
    for (const FieldError& e : parse.errors) std::cerr << "error: " << e.message << "\n";
    return 2;
  }
  const bool geojson = options.format == "geojson";
  if (geojson && !parse.frame) {
    std::cerr << "error: --format geojson needs a geodetic scenario: GeoJSON is WGS84 [lon, lat] (RFC 7946), so the "
                 "scenario must give frame.origin and its positions in [lon, lat]\n";
    return 2;
  }
  const Scenario& scenario = *parse.scenario;
  MissionControl control;
  control.keep_trajectories = !options.png_path.empty() || geojson;
  std::ofstream fix_log;
  if (!options.record_fixes_path.empty()) {
    fix_log.open(options.record_fixes_path, std::ios::binary | std::ios::trunc);
    if (!fix_log) {
      std::cerr << "error: cannot write " << options.record_fixes_path << "\n";
      return 1;
    }
    fix_log << live::JsonLine(live::FixLogHeader(live::SessionSpecOf(scenario)));
    control.observe_fixes = [&](int step, const std::vector<std::optional<Vec2>>& fixes) {
      fix_log << live::JsonLine(live::FixLogStep(step, scenario.uavs, fixes));
    };
  }
  const MissionResult result = RunMission(scenario, control);
  if (fix_log.is_open()) {
    fix_log.close();
    if (!fix_log) {
      std::cerr << "error: cannot write " << options.record_fixes_path << "\n";
      return 1;
    }
  }

  const bool json_to_stdout = options.output_path.empty() || options.output_path == "-";
  std::ostream& summary = json_to_stdout ? std::cerr : std::cout;
  const json::Document document =
      geojson ? json::ResultToGeoJson(result, scenario, *parse.frame) : json::ResultToJson(result, scenario, parse.frame);
  if (!WriteOutput(json_to_stdout ? "-" : options.output_path, json::Dump(document), error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  PrintMissionSummary(summary, scenario, result);
  if (!json_to_stdout) summary << "result: " << options.output_path << "\n";
  if (!options.png_path.empty()) {
    render::RenderOptions render_options;
    render_options.geodetic = parse.frame.has_value();
    const std::vector<unsigned char> png = render::RenderMissionPng(scenario, result, render_options);
    if (!WriteOutput(options.png_path, std::string(png.begin(), png.end()), error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    summary << "picture: " << options.png_path << "\n";
  }
  return 0;
}

}  // namespace

void RegisterRunCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* run = app.add_subcommand("run", "Fly one scenario in simulation and write the result JSON");
  run->add_option("scenario", options->scenario_path, "Scenario JSON file, or - for stdin")->required();
  run->add_option("-o,--output", options->output_path,
                  "Result JSON file, or - for stdout (default: stdout, with the summary on stderr)");
  run->add_option("--format", options->format,
                  "json: the result document; geojson: an RFC 7946 FeatureCollection of the paths and collisions "
                  "(geodetic scenarios only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"json", "geojson"}));
  run->add_option("--method", options->method, "Override planner.method")
      ->check(CLI::IsMember(NamesOf<PlannerMethod>()));
  run->add_option("--seed", options->seed, "Override the scenario's seed")
      ->check(http::IntegerIn(std::uint64_t{0}, std::numeric_limits<std::uint64_t>::max()));
  run->add_option("--png", options->png_path, "Also render the paths to this PNG file");
  run->add_option("--record-fixes", options->record_fixes_path,
                  "Also write the GPS fixes the simulation drew as a fix log (JSON lines) for ecaso replay");
  run->add_option("--max-output", options->max_output_bytes,
                  "Refuse a scenario whose result could exceed this many bytes (worst case: every UAV flies all "
                  "max_steps), before flying it")
      ->capture_default_str()
      ->check(http::IntegerIn(std::uint64_t{1024}, std::numeric_limits<std::uint64_t>::max()));
  run->callback([options, &exit_code] {
    try {
      exit_code = Run(*options);
    } catch (const std::exception& e) {
      std::cerr << "internal error: " << e.what() << "\n";
      exit_code = 1;
    }
  });
}

}  // namespace ecaso::cli
