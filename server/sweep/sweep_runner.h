// Runs a sweep: the plan's missions spread over worker processes, the CSVs, resume and shards.
#pragma once

#include "csv.h"
#include "sweep_spec.h"

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace ecaso::sweep {

struct SweepOptions {
  std::filesystem::path out_dir;
  int jobs = 1;             ///< worker processes; each process serialises its own solves
  int shard_index = 1;      ///< 1-based
  int shard_count = 1;
  bool resume = false;      ///< skip runs already in out_dir/runs.csv
  bool progress_bar = false;  ///< the caller decides (only on a terminal)
};

/// A problem with the user's request rather than the program: exit code 2.
class SweepInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SweepReport {
  int plan_runs = 0;   ///< runs in the whole sweep
  int shard_runs = 0;  ///< runs in this shard
  int resumed = 0;     ///< already in runs.csv
  int ran = 0;
  int failed = 0;
  double seconds = 0.0;
  std::vector<std::string> failures;  ///< one line per failed run
  std::vector<std::filesystem::path> files;
  bool complete = false;  ///< every run of the whole sweep is in runs.csv, so figures were drawn
};

/// Columns shared by runs.csv and timings.csv: run, point, replicate, every grid parameter, seed.
std::vector<std::string> RunKeyColumns();
std::vector<std::string> RunsCsvHeader();
std::vector<std::string> TimingsCsvHeader();

/// Throws SweepInputError for bad options or an out_dir that conflicts with them, and
/// std::runtime_error for internal failures. Runs that fail are reported, not thrown.
SweepReport RunSweep(const SweepPlan& plan, const SweepOptions& options);

}  // namespace ecaso::sweep
