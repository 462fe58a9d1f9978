// Does the chance constraint keep its promise? Four pairs of UAVs fly 100 m side by side, each
// pair pressed together by targets that cross, so nearly every pair-step is planned exactly at
// its required separation (binding). Over those pair-steps, the frequency of a true distance
// below D_th at t + tau must not exceed epsilon beyond its binomial interval with the corrected
// Q_1, and the paper's Q_2 must show its under-estimate: a rate significantly above epsilon.
//
// This is the paper's setting, planner.uncertainty = gps: lambda from the GPS sigma while the
// planner flies on the Kalman estimate. With uncertainty = filter the corrected formula is NOT
// met in closed loop (about 0.13 at epsilon 0.1), because the separation direction comes from
// the same noisy estimate and leans towards its error; docs/results.md shows it and the report
// to the engine owner explains it. Pair-steps of one mission share a filter error, so the
// binomial interval is narrower than the truth; the margins here (about 0.02 and 0.3 against
// 0.1) are far wider than the per-mission cluster interval as well.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr double kEpsilon = 0.1;
constexpr std::int64_t kMinimumBindingPairSteps = 2000;

constexpr const char* kSpec = R"({
  "name": "calibration-test",
  "seed": 29,
  "seeds": 40,
  "base": {
    "name": "calibration-4-parallel-pairs",
    "tau": 1.0,
    "max_steps": 18,
    "stall_steps": 1000,
    "planner": {
      "method": "linearized",
      "roundabout_deg": 0,
      "uncertainty": "gps"
    },
    "uavs": [
      {
        "id": "A1",
        "start": [
          0,
          -0.525
        ],
        "target": [
          100,
          3
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "A2",
        "start": [
          0,
          0.525
        ],
        "target": [
          100,
          -3
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "B1",
        "start": [
          0,
          29.475
        ],
        "target": [
          100,
          33
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "B2",
        "start": [
          0,
          30.525
        ],
        "target": [
          100,
          27
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "C1",
        "start": [
          0,
          59.475
        ],
        "target": [
          100,
          63
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "C2",
        "start": [
          0,
          60.525
        ],
        "target": [
          100,
          57
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "D1",
        "start": [
          0,
          89.475
        ],
        "target": [
          100,
          93
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      },
      {
        "id": "D2",
        "start": [
          0,
          90.525
        ],
        "target": [
          100,
          87
        ],
        "radius": 0.5,
        "sigma": 0.5,
        "v_max": 5
      }
    ],
    "epsilon": 0.1
  },
  "grid": {
    "planner.chance_formula": [
      "marcum-q1",
      "paper-q2"
    ]
  }
})";

struct Tally {
  std::int64_t binding = 0;
  std::int64_t collisions = 0;
  double Rate() const { return static_cast<double>(collisions) / static_cast<double>(binding); }
};

// Wilson score interval at 95%, written out here so the test does not trust the code it checks.
std::pair<double, double> Wilson(const Tally& tally) {
  const double z = 1.959963984540054;
  const double n = static_cast<double>(tally.binding);
  const double p = tally.Rate();
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z / (1 + z * z / n) * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n));
  return {centre - half, centre + half};
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

TEST(Calibration, CorrectedQ1HoldsEpsilonAndPaperQ2ExceedsIt) {
  const fs::path work = fs::temp_directory_path() / ("ecaso_calibration_test_" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  {
    std::ofstream(work / "spec.json") << kSpec;
  }
  const std::string command = std::string(ECASO_BINARY) + " sweep " + (work / "spec.json").string() + " --out " +
                              (work / "out").string() + " --jobs 2 > " + (work / "log.txt").string() + " 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command;

  std::ifstream runs(work / "out" / "runs.csv");
  std::string line;
  ASSERT_TRUE(std::getline(runs, line));
  const auto header = Cells(line);
  auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int formula = column("planner.chance_formula");
  const int binding = column("binding_pair_steps");
  const int collisions = column("binding_collisions");
  const int epsilon = column("epsilon");
  ASSERT_GE(formula, 0);
  ASSERT_GE(binding, 0);
  ASSERT_GE(collisions, 0);
  std::map<std::string, Tally> tallies;
  int rows = 0;
  while (std::getline(runs, line)) {
    const auto cells = Cells(line);
    ASSERT_EQ(cells.size(), header.size());
    ASSERT_DOUBLE_EQ(std::stod(cells[static_cast<std::size_t>(epsilon)]), kEpsilon);
    Tally& tally = tallies[cells[static_cast<std::size_t>(formula)]];
    tally.binding += std::stoll(cells[static_cast<std::size_t>(binding)]);
    tally.collisions += std::stoll(cells[static_cast<std::size_t>(collisions)]);
    ++rows;
  }
  EXPECT_EQ(rows, 2 * 40);
  ASSERT_EQ(tallies.size(), 2u);
  const Tally& corrected = tallies.at("marcum-q1");
  const Tally& paper = tallies.at("paper-q2");
  ASSERT_GE(corrected.binding, kMinimumBindingPairSteps);
  ASSERT_GE(paper.binding, kMinimumBindingPairSteps);

  const auto corrected_interval = Wilson(corrected);
  const auto paper_interval = Wilson(paper);
  // The guarantee: the corrected formula's rate is not significantly above epsilon.
  EXPECT_LE(corrected_interval.first, kEpsilon)
      << "corrected Q_1: " << corrected.collisions << " / " << corrected.binding << " = " << corrected.Rate();
  // The paper's formula under-estimates the risk: its rate is significantly above epsilon,
  // so this test can tell the two formulas apart.
  EXPECT_GT(paper_interval.first, kEpsilon)
      << "paper Q_2: " << paper.collisions << " / " << paper.binding << " = " << paper.Rate();
  EXPECT_GT(paper_interval.first, corrected_interval.second);
  fs::remove_all(work);
}

}  // namespace
