// `ecaso sweep` end to end through the real binary: CSV schema, row count, identical output at
// any --jobs, shards that concatenate to the whole, --resume, and field-named spec errors.
#include "csv.h"
#include "shell.h"
#include "sweep_stats.h"
#include "test_files.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// stdout in `out`, stderr (through a file in `work`) in `err`.
Outcome RunEcaso(const std::string& arguments, const fs::path& work) {
  const fs::path err_path = work / "stderr.txt";
  const ecaso::test::ShellOutcome run =
      ecaso::test::RunShell(ecaso::test::EcasoBinary() + " " + arguments + " 2>" + err_path.string());
  return {run.exit_code, run.output, ecaso::test::ReadFile(err_path)};
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Three UAVs, so that K = 2 really truncates: a head-on pair and a bystander far away.
constexpr const char* kSmallSpec = R"({
  "name": "small",
  "seed": 5,
  "seeds": 3,
  "base": {
    "name": "head-on-plus-one",
    "max_steps": 60,
    "planner": {"method": "linearized"},
    "uavs": [
      {"id": "A", "start": [0, 0], "target": [20, 0], "radius": 0.5, "sigma": 0.5, "v_max": 5},
      {"id": "B", "start": [20, 0], "target": [0, 0], "radius": 0.5, "sigma": 0.5, "v_max": 5},
      {"id": "C", "start": [0, 40], "target": [20, 40], "radius": 0.5, "sigma": 0.5, "v_max": 5}
    ]
  },
  "grid": {"K": [2], "epsilon": [0.1, 0.001]},
  "plots": [{"type": "lines", "file": "extra.png", "title": "Extra distance", "x": "epsilon", "x_log": true,
             "y": "extra_distance", "y_label": "extra distance [m]", "series": "K"}]
})";

const std::vector<std::string> kExpectedRunsHeader = {
    "run", "point", "replicate", "scenario", "variant", "sigma", "K", "planner.method", "planner.separation",
    "planner.uncertainty", "planner.chance_formula", "planner.direction_correction", "epsilon", "seed", "status", "steps", "mission_time", "arrived",
    "collisions", "min_separation", "min_clearance", "extra_distance", "straight_distance", "chance_violations",
    "safety_distance", "l1_worst_shortfall", "solves", "solver_failures", "budget_hits", "wall_clock_hits", "max_gap",
    "nodes", "iterations", "gps_rmse", "filter_rmse", "constrained_pair_steps", "binding_pair_steps",
    "binding_collisions", "completed", "all_arrived", "time_lower_bound", "time_ratio", "extra_percent"};

std::size_t Column(const std::string& name) {
  for (std::size_t i = 0; i < kExpectedRunsHeader.size(); ++i)
    if (kExpectedRunsHeader[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

class SweepTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    work_ = fs::temp_directory_path() / ("ecaso_sweep_test_" + std::to_string(::getpid()));
    fs::remove_all(work_);
    fs::create_directories(work_);
    WriteFile(work_ / "small.json", kSmallSpec);
    const std::string spec = (work_ / "small.json").string();
    jobs1_ = RunEcaso("sweep " + spec + " --out " + (work_ / "jobs1").string() + " --jobs 1", work_);
    jobs2_ = RunEcaso("sweep " + spec + " --out " + (work_ / "jobs2").string() + " --jobs 2", work_);
    shard1_ = RunEcaso("sweep " + spec + " --out " + (work_ / "shard1").string() + " --jobs 2 --shard 1/2", work_);
    shard2_ = RunEcaso("sweep " + spec + " --out " + (work_ / "shard2").string() + " --jobs 2 --shard 2/2", work_);
  }
  static void TearDownTestSuite() { fs::remove_all(work_); }

  static fs::path work_;
  static Outcome jobs1_, jobs2_, shard1_, shard2_;
};

fs::path SweepTest::work_;
Outcome SweepTest::jobs1_, SweepTest::jobs2_, SweepTest::shard1_, SweepTest::shard2_;

TEST_F(SweepTest, RunsCsvHasTheSchemaAndOneRowPerRun) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  const auto lines = Lines(ecaso::test::ReadFile(work_ / "jobs1" / "runs.csv"));
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(ecaso::sweep::SplitCsv(lines[0]), kExpectedRunsHeader);
  // 2 epsilons x 1 K x 3 seeds.
  ASSERT_EQ(lines.size(), 1u + 6u);
  std::set<std::string> seeds, epsilons;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto cells = ecaso::sweep::SplitCsv(lines[i]);
    ASSERT_EQ(cells.size(), kExpectedRunsHeader.size()) << lines[i];
    EXPECT_EQ(cells[0], std::to_string(i - 1)) << "rows are sorted by run";
    EXPECT_EQ(cells[Column("K")], "2") << "K = 2 keeps the first two UAVs";
    EXPECT_EQ(cells[Column("planner.method")], "linearized");
    epsilons.insert(cells[Column("epsilon")]);
    seeds.insert(cells[Column("seed")]);
    EXPECT_NE(cells[Column("status")], "") << "status";
    // The head-on pair must be constrained on some steps, or the sweep measured nothing.
    EXPECT_GT(std::stoi(cells[Column("constrained_pair_steps")]), 0) << lines[i];
  }
  EXPECT_EQ(epsilons, (std::set<std::string>{"0.1", "0.001"}));
  EXPECT_EQ(seeds.size(), 6u) << "each run derives its own seed from the spec seed and its grid index";
}

TEST_F(SweepTest, SummaryHasEveryMetricOfEveryPointWithItsSampleSize) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  const auto lines = Lines(ecaso::test::ReadFile(work_ / "jobs1" / "summary.csv"));
  ASSERT_FALSE(lines.empty());
  const auto header = ecaso::sweep::SplitCsv(lines[0]);
  const std::vector<std::string> tail(header.end() - 6, header.end());
  EXPECT_EQ(tail, (std::vector<std::string>{"metric", "n", "mean", "sd", "ci95_low", "ci95_high"}));
  // Every runs.csv metric but the textual status, for each of the 2 grid points.
  const std::size_t metrics = kExpectedRunsHeader.size() - Column("steps");
  ASSERT_EQ(lines.size(), 1u + 2u * metrics);
  // Recompute one summary from runs.csv: steps at point 0.
  const auto runs = Lines(ecaso::test::ReadFile(work_ / "jobs1" / "runs.csv"));
  std::vector<double> steps;
  for (std::size_t i = 1; i < runs.size(); ++i) {
    const auto cells = ecaso::sweep::SplitCsv(runs[i]);
    if (cells[1] == "0") steps.push_back(std::stod(cells[Column("steps")]));
  }
  ASSERT_EQ(steps.size(), 3u);
  const double mean = (steps[0] + steps[1] + steps[2]) / 3.0;
  bool found = false;
  for (const auto& line : lines) {
    const auto cells = ecaso::sweep::SplitCsv(line);
    if (cells[0] != "0" || cells[header.size() - 6] != "steps") continue;
    found = true;
    EXPECT_EQ(cells[header.size() - 5], "3");
    EXPECT_NEAR(std::stod(cells[header.size() - 4]), mean, 1e-9);
  }
  EXPECT_TRUE(found);
  EXPECT_TRUE(fs::exists(work_ / "jobs1" / "extra.png"));
  EXPECT_GT(fs::file_size(work_ / "jobs1" / "extra.png"), 1000u);
}

TEST_F(SweepTest, OutputIsIdenticalAtOneAndTwoJobs) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  ASSERT_EQ(jobs2_.exit_code, 0) << jobs2_.err;
  EXPECT_EQ(ecaso::test::ReadFile(work_ / "jobs1" / "runs.csv"), ecaso::test::ReadFile(work_ / "jobs2" / "runs.csv"));
  EXPECT_EQ(ecaso::test::ReadFile(work_ / "jobs1" / "summary.csv"), ecaso::test::ReadFile(work_ / "jobs2" / "summary.csv"));
}

TEST_F(SweepTest, ShardsConcatenateToTheWhole) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  ASSERT_EQ(shard1_.exit_code, 0) << shard1_.err;
  ASSERT_EQ(shard2_.exit_code, 0) << shard2_.err;
  const auto whole = Lines(ecaso::test::ReadFile(work_ / "jobs1" / "runs.csv"));
  const auto first = Lines(ecaso::test::ReadFile(work_ / "shard1" / "runs.csv"));
  const auto second = Lines(ecaso::test::ReadFile(work_ / "shard2" / "runs.csv"));
  ASSERT_GT(first.size(), 1u);
  ASSERT_GT(second.size(), 1u);
  EXPECT_EQ(first[0], whole[0]);
  EXPECT_EQ(second[0], whole[0]);
  std::vector<std::string> joined = first;
  joined.insert(joined.end(), second.begin() + 1, second.end());
  EXPECT_EQ(joined, whole);
}

TEST_F(SweepTest, ResumeRunsOnlyTheMissingRunsAndEndsIdentical) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  const fs::path resumed = work_ / "resumed";
  fs::create_directories(resumed);
  auto lines = Lines(ecaso::test::ReadFile(work_ / "jobs1" / "runs.csv"));
  // Keep the header and runs 0, 2, 3, 5: a resume must fill the gaps, not only the tail.
  std::string partial = lines[0] + "\n" + lines[1] + "\n" + lines[3] + "\n" + lines[4] + "\n" + lines[6] + "\n";
  WriteFile(resumed / "runs.csv", partial);
  const Outcome outcome =
      RunEcaso("sweep " + (work_ / "small.json").string() + " --out " + resumed.string() + " --jobs 2 --resume", work_);
  ASSERT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_NE(outcome.out.find(": 2 runs in"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.out.find("4 already done"), std::string::npos) << outcome.out;
  EXPECT_EQ(ecaso::test::ReadFile(resumed / "runs.csv"), ecaso::test::ReadFile(work_ / "jobs1" / "runs.csv"));
}

TEST_F(SweepTest, ExistingOutputNeedsResume) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  const Outcome outcome =
      RunEcaso("sweep " + (work_ / "small.json").string() + " --out " + (work_ / "jobs1").string(), work_);
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.err.find("--resume"), std::string::npos) << outcome.err;
}

TEST_F(SweepTest, NoProgressBarWhenStdoutIsNotATerminal) {
  ASSERT_EQ(jobs1_.exit_code, 0) << jobs1_.err;
  EXPECT_EQ(jobs1_.out.find('\r'), std::string::npos);
  EXPECT_EQ(jobs1_.out.find("ETA"), std::string::npos);
}

TEST_F(SweepTest, BadSpecsGetFieldNamedErrorsAndExitCodeTwo) {
  struct Case {
    std::string spec;
    std::string field;
  };
  const std::string base = R"("base": {"uavs": [{"id": "A", "start": [0, 0], "target": [10, 0]},
                                                {"id": "B", "start": [10, 0], "target": [0, 0]}]})";
  const std::vector<Case> cases = {
      {"{" + base + R"(, "grid": {"epsilon": [0.1, 1.5]}})", "grid.epsilon[1]"},
      {"{" + base + R"(, "grid": {"K": [3]}})", "grid.K[0]"},
      {"{" + base + R"(, "grid": {"planner.method": ["miqp", "magic"]}})", "grid.planner.method[1]"},
      {"{" + base + R"(, "grid": {"epsilonn": [0.1]}})", "grid.epsilonn"},
      {"{" + base + R"(, "seeds": 0})", "seeds"},
      {"{" + base + R"(, "plots": [{"type": "lines", "file": "a.png", "x": "epsilon", "y": "nope"}]})", "plots[0].y"},
      {R"({"base": "missing-file.json"})", "base"},
      {"{" + base + R"(, "grid": {"variants": [{"label": "x", "planner.method": "nlp"}], "planner.method": ["miqp"]}})",
       "grid.variants[0].planner.method"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const fs::path spec = work_ / ("bad" + std::to_string(i) + ".json");
    WriteFile(spec, cases[i].spec);
    const Outcome outcome = RunEcaso("sweep " + spec.string() + " --out " + (work_ / "bad").string(), work_);
    EXPECT_EQ(outcome.exit_code, 2) << cases[i].spec;
    EXPECT_NE(outcome.err.find("error: " + cases[i].field + ":"), std::string::npos)
        << "expected an error naming " << cases[i].field << ", got: " << outcome.err;
  }
  EXPECT_FALSE(fs::exists(work_ / "bad" / "runs.csv"));
}

// Published values: Wilson 95% for 0/10 is [0, 0.2775], for 5/10 is [0.2366, 0.7634]
// (Newcombe 1998, Table I, method 3).
TEST(SweepStats, WilsonIntervalMatchesPublishedValues) {
  const auto empty = ecaso::sweep::WilsonInterval95(0, 10);
  EXPECT_NEAR(empty.low, 0.0, 1e-4);
  EXPECT_NEAR(empty.high, 0.2775, 1e-4);
  const auto half = ecaso::sweep::WilsonInterval95(5, 10);
  EXPECT_NEAR(half.low, 0.2366, 1e-4);
  EXPECT_NEAR(half.high, 0.7634, 1e-4);
}

// 1, 2, 3: mean 2, sd 1, t(0.975, 2) = 4.302653 so the half-width is 4.302653 / sqrt(3).
TEST(SweepStats, StudentIntervalOfThreeValues) {
  const auto summary = ecaso::sweep::Summarise({1.0, 2.0, 3.0});
  EXPECT_EQ(summary.n, 3);
  EXPECT_DOUBLE_EQ(summary.mean, 2.0);
  EXPECT_NEAR(summary.sd, 1.0, 1e-12);
  EXPECT_NEAR(summary.ci95.high - 2.0, 4.302653 / std::sqrt(3.0), 1e-5);
}

// With one cluster per trial, the cluster-robust interval reduces to the Wald interval times
// sqrt(m / (m - 1)).
TEST(SweepStats, ClusterIntervalReducesToWaldForSingletonClusters) {
  std::vector<std::int64_t> successes(100, 0), trials(100, 1);
  for (int i = 0; i < 20; ++i) successes[static_cast<std::size_t>(i)] = 1;
  const auto interval = ecaso::sweep::ClusterRobustInterval95(successes, trials);
  const double wald = 1.959964 * std::sqrt(0.2 * 0.8 / 100.0) * std::sqrt(100.0 / 99.0);
  EXPECT_NEAR(interval.low, 0.2 - wald, 1e-5);
  EXPECT_NEAR(interval.high, 0.2 + wald, 1e-5);
}

}  // namespace
