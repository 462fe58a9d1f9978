// ecaso run SCENARIO.json [-o RESULT.json] [--format json|geojson] [--method M] [--seed N] [--png PATH]
//           [--view auto|detail|fleet] [--focus ID] [--window T0,T1]
//           [--animation PATH.gif] [--frames N] [--frame-ms MS] [--html PATH.html] [--image-size PX]
//           [--record-fixes LOG.jsonl] [--max-output BYTES]
#include "cli_io.h"
#include "commands.h"
#include "ecaso/enum_names.h"
#include "ecaso/mission.h"
#include "ecaso/render/mission_animation.h"
#include "ecaso/render/mission_html.h"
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
  std::string view = "auto";
  std::string focus;
  std::string window;
  std::string animation_path;
  std::string html_path;
  int image_size = 1024;
  int frames = render::AnimationOptions{}.max_frames;
  int frame_ms = render::AnimationOptions{}.frame_ms;
  std::string record_fixes_path;
  std::uint64_t max_output_bytes = json::kDefaultMaxOutputBytes;
};

/// The picture's options from the command line; errors name the option.
std::optional<render::RenderOptions> PictureOptions(const RunOptions& options) {
  render::RenderOptions render_options;
  render_options.width = render_options.height = options.image_size;
  bool ok = true;
  if (const auto view = render::ParseView(options.view)) {
    render_options.view = *view;
  } else {
    std::cerr << "error: --view must be auto, detail or fleet (got \"" << options.view << "\")\n";
    ok = false;
  }
  render_options.focus = options.focus;
  if (!options.window.empty()) {
    render_options.window = render::ParseWindow(options.window);
    if (!render_options.window) {
      std::cerr << "error: --window must be T0,T1 in seconds with 0 <= T0 < T1 (got \"" << options.window << "\")\n";
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  for (const FieldError& e : render::ValidateRenderOptions(render_options)) {
    std::cerr << "error: --" << (e.path == "width" || e.path == "height" ? "image-size" : e.path) << ": " << e.message
              << "\n";
    ok = false;
  }
  if (!ok) return std::nullopt;
  return render_options;
}

int Run(const RunOptions& options) {
  std::string error;
  const std::optional<render::RenderOptions> picture = PictureOptions(options);
  if (!picture) return 2;
  const bool picture_options_given = options.view != "auto" || !options.focus.empty() || !options.window.empty();
  if (picture_options_given && options.png_path.empty()) {
    std::cerr << "error: --view, --focus and --window shape the picture: give --png too\n";
    return 2;
  }
  render::AnimationOptions animation;
  animation.width = animation.height = options.image_size;
  animation.max_frames = options.frames;
  animation.frame_ms = options.frame_ms;
  for (const FieldError& e : options.animation_path.empty() ? std::vector<FieldError>{}
                                                            : render::ValidateAnimationOptions(animation)) {
    const std::string name = e.path == "frame_ms" ? "frame-ms" : e.path == "width" || e.path == "height" ? "image-size" : e.path;
    std::cerr << "error: --" << name << ": " << e.message << "\n";
    return 2;
  }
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
    const bool keep = !options.png_path.empty() || !options.animation_path.empty() || !options.html_path.empty();
    parse.errors = json::CheckResultSize(sized, options.max_output_bytes, "--max-output", 0, keep);
    if (parse.errors.empty() && !options.animation_path.empty()) {
      // Every UAV may fly all max_steps: the frames are bounded before flying, as the result is.
      const std::size_t frames = render::AnimationSteps(static_cast<std::size_t>(sized.max_steps) + 1, animation.max_frames).size();
      const std::uint64_t bound = render::AnimationByteBound(frames, animation.width, animation.height);
      if (bound > options.max_output_bytes) {
        parse.errors.push_back({"--animation", "--animation could write up to " + std::to_string(bound) +
                                                   " bytes, over --max-output " + std::to_string(options.max_output_bytes) +
                                                   "; lower --frames or raise --max-output"});
      }
    }
    if (parse.errors.empty() && !options.html_path.empty()) {
      const std::size_t bound = render::HtmlByteBound(sized);
      if (bound > options.max_output_bytes) {
        parse.errors.push_back({"--html", "--html could write up to " + std::to_string(bound) + " bytes, over --max-output " +
                                              std::to_string(options.max_output_bytes) +
                                              "; lower max_steps or raise --max-output"});
      }
    }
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
  if (const std::vector<FieldError> focus_errors = render::ValidateRenderOptionsFor(scenario, *picture);
      !focus_errors.empty()) {
    for (const FieldError& e : focus_errors) std::cerr << "error: --" << e.path << ": " << e.message << "\n";
    return 2;
  }
  MissionControl control;
  control.keep_trajectories =
      !options.png_path.empty() || !options.animation_path.empty() || !options.html_path.empty() || geojson;
  std::ofstream fix_log;
  if (!options.record_fixes_path.empty()) {
    fix_log.open(options.record_fixes_path, std::ios::binary | std::ios::trunc);
    if (!fix_log) {
      std::cerr << "error: cannot write " << options.record_fixes_path << "\n";
      return 1;
    }
    fix_log << live::JsonLine(live::FixLogHeader(live::SessionSpecOf(scenario)));
    if (scenario.dimensions == 3)
      control.observe_fixes_3d = [&](int step, const std::vector<std::optional<Vec2>>& fixes,
                                     const std::vector<std::optional<double>>& fixes_z) {
        fix_log << live::JsonLine(live::FixLogStep(step, scenario.uavs, fixes, &fixes_z));
      };
    else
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
    render::RenderOptions render_options = *picture;
    render_options.geodetic = parse.frame.has_value();
    const std::vector<unsigned char> png = render::RenderMissionPng(scenario, result, render_options);
    if (!WriteOutput(options.png_path, std::string(png.begin(), png.end()), error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    summary << "picture: " << options.png_path << "\n";
  }
  if (!options.animation_path.empty()) {
    animation.geodetic = parse.frame.has_value();
    const std::vector<unsigned char> gif = render::RenderMissionGif(scenario, result, animation);
    if (!WriteOutput(options.animation_path, std::string(gif.begin(), gif.end()), error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    summary << "animation: " << options.animation_path << "\n";
  }
  if (!options.html_path.empty()) {
    if (!WriteOutput(options.html_path, render::RenderMissionHtml(scenario, result), error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    summary << "replay page: " << options.html_path << "\n";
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
  run->add_option("--view", options->view,
                  "The picture: detail (each UAV in its colour), fleet (paths coloured by extra distance, near "
                  "misses and collisions on top), or auto (fleet from 32 UAVs on); in 3D both colour the paths by "
                  "altitude and add a side panel")
      ->capture_default_str();
  run->add_option("--focus", options->focus, "Fleet picture: this UAV and its neighbours in colour, the rest faded");
  run->add_option("--window", options->window, "Fleet picture: only the paths and conflicts between T0,T1 seconds");
  run->add_option("--animation", options->animation_path,
                  "Also write the mission as an animated GIF: UAVs as dots with half their required distance as a "
                  "ring, short trails, the time, and close pairs lit");
  run->add_option("--html", options->html_path,
                  "Also write a self-contained HTML replay page (trajectories, zones, a canvas player; no network)");
  run->add_option("--image-size", options->image_size,
                  "Side of the --png picture and the --animation frames, pixels (animations at most 2048)")
      ->capture_default_str()
      ->check(http::IntegerIn(render::kMinImageSide, render::kMaxImageSide));
  run->add_option("--frames", options->frames, "Animation: at most this many frames; longer missions are sampled")
      ->capture_default_str()
      ->check(http::IntegerIn(1, render::kMaxAnimationFrames));
  run->add_option("--frame-ms", options->frame_ms, "Animation: milliseconds per frame")
      ->capture_default_str()
      ->check(http::IntegerIn(render::kMinFrameMs, render::kMaxFrameMs));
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
