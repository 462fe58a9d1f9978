// An experiment spec for `ecaso sweep`: base scenario(s) plus a grid of parameters, the number
// of seeded runs per grid point and the plots to draw. Parsed with field-named errors, like a
// scenario, and expanded into a deterministic list of grid points and runs.
#pragma once

#include "ecaso/scenario.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/validation.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ecaso::sweep {

enum class SweepKind {
  kMissions,        ///< fly one mission per run (Figs. 4-6, calibration, methods)
  kSafetyDistance,  ///< pure math: lambda against epsilon (Fig. 3); no missions, no runs.csv
};

/// The grid parameters, in nesting order (first outermost). Every runs.csv row carries the
/// effective value of each, so the schema is the same for every spec.
inline const std::vector<std::string>& GridParameterNames() {
  static const std::vector<std::string> names = {"scenario",          "variant",
                                                 "sigma",             "K",
                                                 "planner.method",    "planner.separation",
                                                 "planner.uncertainty", "planner.chance_formula",
                                                 "planner.direction_correction", "epsilon"};
  return names;
}

/// A plot request. `x`, `series` and `panels` name grid parameters; `y` (and `x` for scatter)
/// name runs.csv metrics.
struct PlotSpec {
  std::string type;  ///< "lines", "scatter", "calibration" or "safety-distance"
  std::string file;  ///< PNG name inside --out
  std::string title;
  std::string x;
  std::string y;
  std::string series;
  std::string panels;
  std::string x_label;
  std::string y_label;
  bool x_log = false;
  bool y_log = false;
};

/// A named bundle of grid-parameter settings applied together (e.g. method "miqp" with
/// separation "paper-l1"), so that a comparison need not be a full Cartesian product.
struct Variant {
  std::string label;
  nlohmann::json settings = nlohmann::json::object();  ///< grid parameter name -> value
};

struct BaseScenario {
  std::string label;  ///< the scenario's "name"
  nlohmann::json document;
  std::string origin;  ///< the spec field it came from, for error messages
  /// Set for a generated base ({"generate": {"layout": "random", "uavs": [...]}}): each run
  /// draws its own layout with the run's seed, so replicates fly different fleets. `document`
  /// holds the layout of the spec seed, for validation.
  std::optional<GeneratorSettings> generator;
};

/// The safety-distance kind: lambda over an epsilon grid for several sigmas.
struct SafetyDistanceGrid {
  std::vector<double> epsilons;
  std::vector<double> sigmas;  ///< per-UAV GPS sigma; the pair's s = sqrt(2) sigma, m
  double radius = 0.5;         ///< each UAV's radius, D_th = 2 r, m
};

struct SweepSpec {
  std::string name;
  SweepKind kind = SweepKind::kMissions;
  std::uint64_t seed = 1;
  int seed_count = 15;                       ///< runs per grid point
  std::vector<std::uint64_t> explicit_seeds;  ///< when given, replicate r uses explicit_seeds[r] at every point
  double run_time_limit = 0.0;               ///< wall-clock cap per mission, s; 0 means none
  std::vector<BaseScenario> bases;
  /// Axis values per grid parameter, indexed like GridParameterNames(); an empty axis is not varied.
  std::vector<std::vector<nlohmann::json>> axes;
  std::vector<Variant> variants;
  SafetyDistanceGrid safety_distance;
  std::vector<PlotSpec> plots;
};

struct SpecParse {
  std::optional<SweepSpec> spec;
  std::vector<FieldError> errors;
};

/// `spec_dir` resolves relative "base" paths. Each grid point's scenario is also parsed and
/// validated here, so that a bad value is reported up front with the grid field that caused it.
SpecParse ParseSweepSpec(const nlohmann::json& document, const std::filesystem::path& spec_dir);
SpecParse LoadSweepSpec(const std::filesystem::path& path);

/// One cell of the grid: its index, each grid parameter's effective value as text, and the
/// scenario to fly (seed not yet set).
struct GridPoint {
  int index = 0;
  std::vector<std::string> parameters;  ///< effective values, indexed like GridParameterNames()
  Scenario scenario;
  std::optional<GeneratorSettings> generator;  ///< from a generated base
};

/// The scenario a run flies: the point's, with the run's seed and, for a generated base, the
/// layout drawn with that seed (`ecaso scenario random --uavs K --seed S` gives the same fleet).
Scenario RunScenario(const GridPoint& point, std::uint64_t seed);

struct Run {
  int run = 0;  ///< global index: replicate * points + point, so contiguous shards mix all points
  int point = 0;
  int replicate = 0;
  std::uint64_t seed = 0;
};

struct SweepPlan {
  SweepSpec spec;
  std::vector<GridPoint> points;
  std::vector<Run> runs;  ///< sorted by run
};

/// Expands a parsed spec. Errors (a grid value the scenario parser rejects) name the grid field.
std::vector<FieldError> ExpandSweep(const SweepSpec& spec, SweepPlan& plan);

/// Mission seed of a run: a SplitMix64 mix of the spec seed, the grid point and the replicate,
/// kept below 2^53 so that it survives any JSON reader.
std::uint64_t DeriveRunSeed(std::uint64_t spec_seed, int point, int replicate);

/// Runs [begin, end) of shard `index` (1-based) out of `count`: contiguous, in run order.
std::pair<int, int> ShardRange(int run_count, int index, int count);

}  // namespace ecaso::sweep
