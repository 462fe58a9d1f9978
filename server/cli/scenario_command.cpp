// ecaso scenario random --uavs K [--seed S] | circle --uavs K | sphere --uavs K [--radius R] | a crowded
// layout (line-swap, crossing, dense, formation, rvo-circle): a generated fleet, as scenario JSON.
#include "cli_io.h"
#include "commands.h"
#include "ecaso/enum_names.h"
#include "ecaso/scenario_generator.h"
#include "integer_option.h"
#include "json_codec.h"
#include "result_size.h"

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>
#include <memory>
#include <sstream>
#include <string>

namespace ecaso::cli {
namespace {

struct ScenarioOptions {
  int uavs = 0;
  std::uint64_t seed = 1;
  double sigma = 1.0;
  std::string method = AsString(PlannerSettings{}.method);
  std::string output_path = "-";
  int obstacles = 0;
  int dims = 2;
  std::optional<double> level;
  std::optional<double> radius;
};

int Generate(GeneratedLayout layout, const ScenarioOptions& o) {
  GeneratorSettings settings;
  settings.layout = layout;
  settings.uavs = o.uavs;
  settings.seed = o.seed;
  settings.sigma = o.sigma;
  settings.obstacles = o.obstacles;
  settings.dimensions = o.dims;
  settings.level = o.level;
  settings.radius = o.radius;
  // CLI11 admits only the table's names, so the lookup cannot miss.
  settings.method = FromString<PlannerMethod>(o.method).value_or(PlannerSettings{}.method);
  const GeneratedScenario generated = GenerateScenario(settings);
  if (!generated.scenario) {
    // The generator names its settings as the options do, without the dashes.
    std::cerr << "error: --" << generated.error << "\n";
    return 2;
  }
  Scenario scenario = *generated.scenario;
  // `ecaso run` with its defaults flies what this writes: a fleet whose trajectories alone would
  // take the result's worst case past run's default --max-output is written with them off.
  const std::uint64_t with_trajectories = json::EstimateResultSize(scenario, 0, false).Largest();
  Scenario lean = scenario;
  lean.output.trajectories = false;
  if (with_trajectories > json::kDefaultMaxOutputBytes &&
      json::EstimateResultSize(lean, 0, false).Largest() <= json::kDefaultMaxOutputBytes) {
    char megabytes[32];
    std::snprintf(megabytes, sizeof megabytes, "%.1f", static_cast<double>(with_trajectories) / 1e6);
    std::cerr << "note: output.trajectories is off: with them the result could take up to " << megabytes
              << " MB, above ecaso run's default --max-output\n";
    scenario = std::move(lean);
  }
  std::string error;
  if (!WriteOutput(o.output_path, json::Dump(json::ScenarioToJson(scenario)), error)) {
    std::cerr << "error: " << error << "\n";
    return 1;
  }
  return 0;
}

const CLI::Validator kSeed = http::IntegerIn(std::uint64_t{0}, std::numeric_limits<std::uint64_t>::max());

void AddFlatOptions(CLI::App* cmd, ScenarioOptions& o) {
  std::ostringstream sigma;
  sigma << "Every UAV's GPS sigma per axis, m (default " << o.sigma << ")";
  cmd->add_option("--sigma", o.sigma, sigma.str())->check(CLI::PositiveNumber);
  cmd->add_option("--method", o.method, "planner.method of the scenario (default: the scenario default, qp)")
      ->check(CLI::IsMember(NamesOf<PlannerMethod>()));
  cmd->add_option("-o,--output", o.output_path, "Scenario JSON file, or - for stdout (default)");
}

void AddFleetOptions(CLI::App* cmd, ScenarioOptions& o) {
  cmd->add_option("--uavs", o.uavs, "Fleet size K")->required()->check(http::IntegerIn(1, kMaxGeneratedUavs));
  AddFlatOptions(cmd, o);
}

void AddCommonOptions(CLI::App* cmd, ScenarioOptions& o) {
  AddFleetOptions(cmd, o);
  cmd->add_option("--dims", o.dims,
                  "2 (default), or 3: the same horizontal layout, with altitudes in an airspace of 0 to 100 m")
      ->check(http::IntegerIn(2, 3));
  cmd->add_option("--level", o.level,
                  "With --dims 3: every start and target at this altitude, m, in [10, 90] (circle default 50; "
                  "random default: each drawn uniform in [10, 90])");
}

}  // namespace

void RegisterScenarioCommand(CLI::App& app, int& exit_code) {
  CLI::App* scenario = app.add_subcommand(
      "scenario", "Write a generated fleet scenario (random-K, circle-K, sphere-K, or a crowded layout) as JSON");
  scenario->require_subcommand(1);

  auto random_options = std::make_shared<ScenarioOptions>();
  CLI::App* random = scenario->add_subcommand(
      "random", "K UAVs, starts and targets uniform in a square of side 20 sqrt(K) m, >= 3 m apart, "
                "|target - start| >= side / 3");
  AddCommonOptions(random, *random_options);
  random->add_option("--seed", random_options->seed, "Seeds the layout and the scenario's GPS noise (default 1)")
      ->check(kSeed);
  random->add_option("--obstacles", random_options->obstacles,
                     "Rectangular blocks 6 to 14 m a side in the square, >= 6 m apart, UAVs >= 6 m clear of them (default 0)")
      ->check(http::IntegerIn(0, kMaxGeneratedObstacles));
  random->callback([random_options, &exit_code] { exit_code = Generate(GeneratedLayout::kRandom, *random_options); });

  auto circle_options = std::make_shared<ScenarioOptions>();
  CLI::App* circle = scenario->add_subcommand(
      "circle", "K UAVs on a circle of radius 5 K / (2 pi) + 20 m, each flying to its antipode");
  AddCommonOptions(circle, *circle_options);
  circle->add_option("--seed", circle_options->seed, "The scenario's GPS noise seed (default 1)")
      ->check(kSeed);
  circle->callback([circle_options, &exit_code] { exit_code = Generate(GeneratedLayout::kCircle, *circle_options); });

  auto sphere_options = std::make_shared<ScenarioOptions>();
  sphere_options->dims = 3;
  CLI::App* sphere = scenario->add_subcommand(
      "sphere", "3D: K UAVs evenly on a sphere (a Fibonacci lattice), each flying to its antipode, in an airspace "
                "of 0 to 2 (R + 10) m; sigma_vertical 1.5 sigma");
  AddFleetOptions(sphere, *sphere_options);
  sphere->add_option("--radius", sphere_options->radius,
                     "Sphere radius R, m (default 3.5 sqrt(K): 154 m^2 a UAV, as RVO2-3D's Sphere demo, 812 UAVs on "
                     "100 m; nearest neighbours about 10.8 m apart, beyond the 6.96 m a pair needs on its first fixes "
                     "at sigma 1 m); at least the radius that keeps neighbours 3 m apart");
  sphere->add_option("--dims", sphere_options->dims, "3 (the default and only value: the sphere is 3D)")
      ->check(http::IntegerIn(3, 3));
  sphere->add_option("--seed", sphere_options->seed, "The scenario's GPS noise seed (default 1)")->check(kSeed);
  sphere->callback([sphere_options, &exit_code] { exit_code = Generate(GeneratedLayout::kSphere, *sphere_options); });

  // The crowded layouts: 2D, each at its own default size; the generator checks the shape K must have.
  struct Crowded {
    GeneratedLayout layout;
    const char* help;
    const char* uavs_help;
    bool seeded_layout;
    double sigma;
  };
  const Crowded crowded[] = {
      {GeneratedLayout::kLineSwap, "Two facing rows of K / 2 swapping places, 6 m apart in a row, 100 m across",
       "Fleet size K, even: two rows of K / 2 (default 40)", false, 1.0},
      {GeneratedLayout::kCrossing,
       "Four n x n blocks 50 m N, E, S and W of one centre, 6 m apart, each crossing to the opposite block's place",
       "Fleet size K = 4 n^2, n from 1 to 8 (default 64: 4x4 blocks)", false, 1.0},
      {GeneratedLayout::kDense,
       "random's rules at a quarter of its area a UAV: a square of side 10 sqrt(K) m, 100 m^2 a UAV",
       "Fleet size K (default 256)", true, 1.0},
      {GeneratedLayout::kFormation,
       "An n x n grid 6 m apart to a random permutation of itself, no UAV in place, each hovering on arrival",
       "Fleet size K = n^2, n >= 2 (default 100: a 10x10 grid)", true, 1.0},
      {GeneratedLayout::kRvoCircle,
       "RVO2's Circle demo: K UAVs on a 200 m circle to their antipodes, radius 1.5 m, v_max 2 m/s, tau 0.25 s",
       "Fleet size K, 1 to 400 (default 250)", false, 0.5},
  };
  for (const Crowded& c : crowded) {
    auto options = std::make_shared<ScenarioOptions>();
    options->uavs = DefaultUavs(c.layout);
    options->sigma = c.sigma;
    CLI::App* cmd = scenario->add_subcommand(AsString(c.layout), c.help);
    cmd->add_option("--uavs", options->uavs, c.uavs_help)->check(http::IntegerIn(1, kMaxGeneratedUavs));
    AddFlatOptions(cmd, *options);
    cmd->add_option("--seed", options->seed,
                    c.seeded_layout ? "Seeds the layout and the scenario's GPS noise (default 1)"
                                    : "The scenario's GPS noise seed (default 1)")
        ->check(kSeed);
    const GeneratedLayout layout = c.layout;
    cmd->callback([options, layout, &exit_code] { exit_code = Generate(layout, *options); });
  }
}

}  // namespace ecaso::cli
