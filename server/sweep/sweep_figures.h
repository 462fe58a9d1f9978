// The figures and tables a sweep spec asks for, drawn from its runs.csv and timings.csv.
#pragma once

#include "csv.h"
#include "sweep_spec.h"

#include <filesystem>
#include <vector>

namespace ecaso::sweep {

/// Each plot of the spec as PNG plus a Markdown table of what it shows (same name, .md), and
/// calibration.csv for a calibration plot. Returns the files written.
std::vector<std::filesystem::path> WriteSweepFigures(const SweepPlan& plan, const CsvTable& runs,
                                                     const CsvTable& timings, const std::filesystem::path& out_dir);

/// The safety-distance kind: safety_distance.csv (lambda from the corrected Q_1 and the paper's
/// Q_2, with the s sqrt(2 ln(1/eps)) growth law) and its plots.
std::vector<std::filesystem::path> WriteSafetyDistanceOutputs(const SweepSpec& spec, const std::filesystem::path& out_dir);

}  // namespace ecaso::sweep
