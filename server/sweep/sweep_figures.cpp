#include "sweep_figures.h"

#include "ecaso/chance.h"
#include "ecaso/render/plot.h"
#include "sweep_metrics.h"
#include "sweep_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

namespace ecaso::sweep {
namespace {

namespace fs = std::filesystem;
using render::PlotPanel;
using render::PlotSeries;

struct RunValues {
  int point = 0;
  std::map<std::string, double> numbers;  // metric -> value, only non-empty cells
};

int ParameterIndex(const std::string& name) {
  const auto& names = GridParameterNames();
  return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
}

const std::string& ParameterValue(const SweepPlan& plan, int point, const std::string& name) {
  static const std::string none;
  if (name.empty()) return none;
  return plan.points[static_cast<std::size_t>(point)].parameters[static_cast<std::size_t>(ParameterIndex(name))];
}

// Distinct values of a grid parameter in grid order; numbers sort numerically.
std::vector<std::string> ParameterValues(const SweepPlan& plan, const std::string& name) {
  std::vector<std::string> values;
  if (name.empty()) return {std::string{}};
  for (const auto& point : plan.points) {
    const std::string& value = point.parameters[static_cast<std::size_t>(ParameterIndex(name))];
    if (std::find(values.begin(), values.end(), value) == values.end()) values.push_back(value);
  }
  if (name == "epsilon" || name == "sigma" || name == "K")
    std::sort(values.begin(), values.end(),
              [](const std::string& a, const std::string& b) { return std::strtod(a.c_str(), nullptr) < std::strtod(b.c_str(), nullptr); });
  return values;
}

std::string Display(const std::string& name, const std::string& value) {
  if (name == "epsilon") return "ε = " + value;
  if (name == "sigma") return "σ = " + value + " m";
  if (name == "K") return "K = " + value;
  return value;
}

std::string DefaultAxisLabel(const std::string& name) {
  if (name == "epsilon") return "tolerated collision probability ε";
  if (name == "sigma") return "GPS σ [m]";
  if (name == "K") return "number of UAVs K";
  return name;
}

std::vector<RunValues> CollectRuns(const CsvTable& runs, const CsvTable& timings) {
  std::map<std::string, std::vector<std::string>> timing_by_run;
  const int timing_run = timings.Column("run");
  for (const auto& row : timings.rows) timing_by_run[row[static_cast<std::size_t>(timing_run)]] = row;
  std::vector<RunValues> out;
  const int run_column = runs.Column("run");
  const int point_column = runs.Column("point");
  auto add = [](RunValues& values, const CsvTable& table, const std::vector<std::string>& row,
                const std::vector<std::string>& names) {
    for (const auto& name : names) {
      const int column = table.Column(name);
      if (column < 0) continue;
      const std::string& cell = row[static_cast<std::size_t>(column)];
      if (!cell.empty()) values.numbers[name] = std::strtod(cell.c_str(), nullptr);
    }
  };
  for (const auto& row : runs.rows) {
    RunValues values;
    values.point = std::stoi(row[static_cast<std::size_t>(point_column)]);
    add(values, runs, row, RunMetricNames());
    const auto timing = timing_by_run.find(row[static_cast<std::size_t>(run_column)]);
    if (timing != timing_by_run.end()) add(values, timings, timing->second, TimingMetricNames());
    out.push_back(std::move(values));
  }
  return out;
}

std::string Cell(double value) {
  if (!std::isfinite(value)) return "–";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

std::string MeanWithInterval(const SampleSummary& summary) {
  if (summary.n == 0) return "–";
  return Cell(summary.mean) + " [" + Cell(summary.ci95.low) + ", " + Cell(summary.ci95.high) + "]";
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

fs::path TablePath(const fs::path& png) {
  fs::path table = png;
  table.replace_extension(".md");
  return table;
}

using Key = std::tuple<std::string, std::string, std::string>;  // panel, series, x

// Lines: y's mean with its 95% CI against a grid parameter, one line per series value.
void DrawLines(const SweepPlan& plan, const PlotSpec& plot, const std::vector<RunValues>& runs, const fs::path& png) {
  std::map<Key, std::vector<double>> samples;
  for (const auto& run : runs) {
    const auto value = run.numbers.find(plot.y);
    if (value == run.numbers.end()) continue;
    samples[{ParameterValue(plan, run.point, plot.panels), ParameterValue(plan, run.point, plot.series),
             ParameterValue(plan, run.point, plot.x)}]
        .push_back(value->second);
  }
  const auto panels = ParameterValues(plan, plot.panels);
  const auto series_values = ParameterValues(plan, plot.series);
  const auto xs = ParameterValues(plan, plot.x);
  render::Figure figure;
  std::string table;
  for (const auto& panel_value : panels) {
    PlotPanel panel;
    panel.title = plot.title + (plot.panels.empty() ? "" : ", " + Display(plot.panels, panel_value));
    panel.x_label = plot.x_label.empty() ? DefaultAxisLabel(plot.x) : plot.x_label;
    panel.y_label = plot.y_label.empty() ? plot.y : plot.y_label;
    panel.x_log = plot.x_log;
    panel.y_log = plot.y_log;
    table += "**" + panel.title + "**: " + panel.y_label + ", mean [95% CI]\n\n| " + panel.x_label + " |";
    for (const auto& s : series_values) table += " " + (plot.series.empty() ? plot.y : Display(plot.series, s)) + " |";
    table += "\n|---|";
    for (std::size_t i = 0; i < series_values.size(); ++i) table += "---|";
    table += "\n";
    std::map<std::string, std::vector<std::string>> table_rows;
    for (const auto& series_value : series_values) {
      PlotSeries series;
      series.label = plot.series.empty() ? "" : Display(plot.series, series_value);
      for (const auto& x : xs) {
        const auto it = samples.find({panel_value, series_value, x});
        const SampleSummary summary = it == samples.end() ? SampleSummary{} : Summarise(it->second);
        table_rows[x].push_back(MeanWithInterval(summary));
        if (summary.n == 0) continue;
        series.x.push_back(std::strtod(x.c_str(), nullptr));
        series.y.push_back(summary.mean);
        series.y_low.push_back(summary.ci95.low);
        series.y_high.push_back(summary.ci95.high);
      }
      panel.series.push_back(std::move(series));
    }
    for (const auto& x : xs) {
      table += "| " + x + " |";
      for (const auto& cell : table_rows[x]) table += " " + cell + " |";
      table += "\n";
    }
    table += "\n";
    figure.panels.push_back(std::move(panel));
  }
  render::WritePlotPng(figure, png);
  WriteText(TablePath(png), table);
}

// Scatter: one point per series value at (mean x, mean y) with both 95% CIs.
void DrawScatter(const SweepPlan& plan, const PlotSpec& plot, const std::vector<RunValues>& runs, const fs::path& png) {
  std::map<std::pair<std::string, std::string>, std::pair<std::vector<double>, std::vector<double>>> samples;
  for (const auto& run : runs) {
    const auto x = run.numbers.find(plot.x);
    const auto y = run.numbers.find(plot.y);
    if (x == run.numbers.end() || y == run.numbers.end()) continue;
    auto& sample = samples[{ParameterValue(plan, run.point, plot.panels), ParameterValue(plan, run.point, plot.series)}];
    sample.first.push_back(x->second);
    sample.second.push_back(y->second);
  }
  render::Figure figure;
  std::string table;
  const auto series_values = ParameterValues(plan, plot.series);
  for (const auto& panel_value : ParameterValues(plan, plot.panels)) {
    PlotPanel panel;
    panel.title = plot.title + (plot.panels.empty() ? "" : ", " + Display(plot.panels, panel_value));
    panel.x_label = plot.x_label.empty() ? plot.x : plot.x_label;
    panel.y_label = plot.y_label.empty() ? plot.y : plot.y_label;
    panel.x_log = plot.x_log;
    panel.y_log = plot.y_log;
    table += "**" + panel.title + "**: mean [95% CI]\n\n| " + (plot.series.empty() ? "" : plot.series) + " | n | " +
             panel.x_label + " | " + panel.y_label + " |\n|---|---|---|---|\n";
    for (std::size_t i = 0; i < series_values.size(); ++i) {
      const auto it = samples.find({panel_value, series_values[i]});
      if (it == samples.end()) continue;
      const SampleSummary x = Summarise(it->second.first);
      const SampleSummary y = Summarise(it->second.second);
      PlotSeries series;
      series.label = plot.series.empty() ? "" : Display(plot.series, series_values[i]);
      series.color = static_cast<int>(i);
      series.draw_line = false;
      series.x = {x.mean};
      series.y = {y.mean};
      series.x_low = {x.ci95.low};
      series.x_high = {x.ci95.high};
      series.y_low = {y.ci95.low};
      series.y_high = {y.ci95.high};
      panel.series.push_back(std::move(series));
      table += "| " + series_values[i] + " | " + std::to_string(x.n) + " | " + MeanWithInterval(x) + " | " +
               MeanWithInterval(y) + " |\n";
    }
    table += "\n";
    figure.panels.push_back(std::move(panel));
  }
  render::WritePlotPng(figure, png);
  WriteText(TablePath(png), table);
}

struct CalibrationCell {
  std::int64_t trials = 0;
  std::int64_t collisions = 0;
  std::vector<std::int64_t> run_trials, run_collisions;
};

// Calibration: empirical frequency of true distance < D_th at t + tau over binding pair-steps,
// against the nominal epsilon, on log-log axes with y = x.
std::vector<fs::path> DrawCalibration(const SweepPlan& plan, const PlotSpec& plot, const std::vector<RunValues>& runs,
                                      const fs::path& png) {
  const std::string series_parameter = plot.series.empty() ? "variant" : plot.series;
  std::map<Key, CalibrationCell> cells;
  for (const auto& run : runs) {
    const auto trials = run.numbers.find("binding_pair_steps");
    const auto collisions = run.numbers.find("binding_collisions");
    if (trials == run.numbers.end() || collisions == run.numbers.end()) continue;
    CalibrationCell& cell = cells[{ParameterValue(plan, run.point, plot.panels),
                                   ParameterValue(plan, run.point, series_parameter),
                                   ParameterValue(plan, run.point, "epsilon")}];
    cell.trials += static_cast<std::int64_t>(trials->second);
    cell.collisions += static_cast<std::int64_t>(collisions->second);
    cell.run_trials.push_back(static_cast<std::int64_t>(trials->second));
    cell.run_collisions.push_back(static_cast<std::int64_t>(collisions->second));
  }
  const auto epsilons = ParameterValues(plan, "epsilon");
  const auto series_values = ParameterValues(plan, series_parameter);
  std::string csv =
      "panel,series,epsilon,runs,binding_pair_steps,binding_collisions,rate,wilson95_low,wilson95_high,"
      "cluster95_low,cluster95_high,rate_over_epsilon\n";
  std::string table;
  render::Figure figure;
  for (const auto& panel_value : ParameterValues(plan, plot.panels)) {
    PlotPanel panel;
    panel.title = plot.title + (plot.panels.empty() ? "" : ", " + Display(plot.panels, panel_value));
    panel.x_label = plot.x_label.empty() ? "nominal ε (per pair-step)" : plot.x_label;
    panel.y_label = plot.y_label.empty() ? "empirical P(|true separation| < D_th) at t+τ" : plot.y_label;
    panel.x_log = true;
    panel.y_log = true;
    table += "**" + panel.title +
             "**: binding pair-steps, collisions at t+τ (true distance < D_th), rate with 95% Wilson and "
             "cluster-robust (per-mission) intervals\n\n| " +
             series_parameter +
             " | ε | pair-steps | collisions | rate | Wilson 95% | cluster 95% | rate/ε |\n"
             "|---|---|---|---|---|---|---|---|\n";
    double low = 1.0, high = 0.0;
    for (std::size_t i = 0; i < series_values.size(); ++i) {
      PlotSeries series;
      series.label = series_values[i];
      series.color = static_cast<int>(i);
      for (const auto& epsilon_text : epsilons) {
        const auto it = cells.find({panel_value, series_values[i], epsilon_text});
        if (it == cells.end()) continue;
        const CalibrationCell& cell = it->second;
        const double epsilon = std::strtod(epsilon_text.c_str(), nullptr);
        const double rate = cell.trials > 0 ? static_cast<double>(cell.collisions) / static_cast<double>(cell.trials) : std::nan("");
        const Interval wilson = WilsonInterval95(cell.collisions, cell.trials);
        const Interval cluster = ClusterRobustInterval95(cell.run_collisions, cell.run_trials);
        csv += panel_value + "," + series_values[i] + "," + epsilon_text + "," + std::to_string(cell.run_trials.size()) +
               "," + std::to_string(cell.trials) + "," + std::to_string(cell.collisions) + "," + FormatNumber(rate) + "," +
               FormatNumber(wilson.low) + "," + FormatNumber(wilson.high) + "," + FormatNumber(cluster.low) + "," +
               FormatNumber(cluster.high) + "," + FormatNumber(rate / epsilon) + "\n";
        table += "| " + series_values[i] + " | " + epsilon_text + " | " + std::to_string(cell.trials) + " | " +
                 std::to_string(cell.collisions) + " | " + Cell(rate) + " | [" + Cell(wilson.low) + ", " +
                 Cell(wilson.high) + "] | [" + Cell(cluster.low) + ", " + Cell(cluster.high) + "] | " +
                 Cell(rate / epsilon) + " |\n";
        if (cell.trials == 0) continue;
        series.x.push_back(epsilon);
        series.y.push_back(rate);
        series.y_low.push_back(wilson.low);
        series.y_high.push_back(wilson.high);
        low = std::min(low, epsilon);
        high = std::max(high, epsilon);
      }
      panel.series.push_back(std::move(series));
    }
    table += "\n";
    if (low <= high) panel.references.push_back({"y = x (exact calibration)", low / 1.5, low / 1.5, high * 1.5, high * 1.5, 2});
    figure.panels.push_back(std::move(panel));
  }
  render::WritePlotPng(figure, png);
  WriteText(TablePath(png), table);
  const fs::path csv_path = png.parent_path() / "calibration.csv";
  WriteText(csv_path, csv);
  return {png, TablePath(png), csv_path};
}

}  // namespace

std::vector<fs::path> WriteSweepFigures(const SweepPlan& plan, const CsvTable& runs, const CsvTable& timings,
                                        const fs::path& out_dir) {
  const auto values = CollectRuns(runs, timings);
  std::vector<fs::path> files;
  for (const auto& plot : plan.spec.plots) {
    const fs::path png = out_dir / plot.file;
    if (plot.type == "lines") {
      DrawLines(plan, plot, values, png);
      files.insert(files.end(), {png, TablePath(png)});
    } else if (plot.type == "scatter") {
      DrawScatter(plan, plot, values, png);
      files.insert(files.end(), {png, TablePath(png)});
    } else if (plot.type == "calibration") {
      for (auto& file : DrawCalibration(plan, plot, values, png)) files.push_back(file);
    }
  }
  return files;
}

std::vector<fs::path> WriteSafetyDistanceOutputs(const SweepSpec& spec, const fs::path& out_dir) {
  const SafetyDistanceGrid& grid = spec.safety_distance;
  const double d_th = 2.0 * grid.radius;
  std::string csv =
      "sigma,sigma_rel,d_th,epsilon,lambda_q1,has_root_q1,lambda_paper_q2,has_root_paper_q2,required_q1,"
      "growth_law,lambda_q1_over_growth_law,true_risk_at_paper_lambda\n";
  std::vector<PlotSeries> by_epsilon, by_growth;
  for (std::size_t i = 0; i < grid.sigmas.size(); ++i) {
    const double sigma = grid.sigmas[i];
    const double sigma_rel = std::sqrt(2.0) * sigma;
    PlotSeries corrected, paper, growth;
    corrected.label = "σ = " + FormatNumber(sigma) + " m";
    corrected.color = paper.color = growth.color = static_cast<int>(i);
    paper.line_style = 2;
    paper.draw_markers = corrected.draw_markers = growth.draw_markers = false;
    growth.label = corrected.label;
    for (double epsilon : grid.epsilons) {
      const SafetyDistance q1 = ComputeSafetyDistance(epsilon, sigma_rel, d_th, ChanceFormula::kCorrectQ1);
      const SafetyDistance q2 = ComputeSafetyDistance(epsilon, sigma_rel, d_th, ChanceFormula::kPaperQ2);
      const double growth_law = sigma_rel * std::sqrt(2.0 * std::log(1.0 / epsilon));
      // The risk the paper's lambda really carries, under the correct law, at the distance the
      // planner would keep (never below D_th).
      const double true_risk = CollisionProbability(std::max(q2.lambda, d_th), sigma_rel, d_th);
      csv += FormatNumber(sigma) + "," + FormatNumber(sigma_rel) + "," + FormatNumber(d_th) + "," + FormatNumber(epsilon) +
             "," + FormatNumber(q1.lambda) + "," + (q1.has_root ? "1" : "0") + "," + FormatNumber(q2.lambda) + "," +
             (q2.has_root ? "1" : "0") + "," + FormatNumber(std::max(q1.lambda, d_th)) + "," + FormatNumber(growth_law) +
             "," + FormatNumber(q1.lambda / growth_law) + "," + FormatNumber(true_risk) + "\n";
      corrected.x.push_back(epsilon);
      corrected.y.push_back(q1.lambda);
      paper.x.push_back(epsilon);
      paper.y.push_back(q2.lambda);
      growth.x.push_back(std::sqrt(2.0 * std::log(1.0 / epsilon)));
      growth.y.push_back(q1.lambda);
    }
    by_epsilon.push_back(std::move(corrected));
    by_epsilon.push_back(std::move(paper));
    by_growth.push_back(std::move(growth));
  }
  // A data-free series that puts "dashed = paper's Q_2" in the legend once.
  PlotSeries paper_key;
  paper_key.label = "dashed: paper's Q₂ (under-estimates)";
  paper_key.color = render::PaletteSize() - 1;
  paper_key.line_style = 2;
  paper_key.draw_markers = false;
  by_epsilon.push_back(std::move(paper_key));

  std::vector<fs::path> files;
  const fs::path csv_path = out_dir / "safety_distance.csv";
  WriteText(csv_path, csv);
  files.push_back(csv_path);
  const double from = grid.epsilons.front(), to = grid.epsilons.back();
  for (const auto& plot : spec.plots) {
    render::Figure figure;
    PlotPanel versus_epsilon;
    versus_epsilon.title = plot.title.empty() ? "Safety distance λ against ε (r = " + FormatNumber(grid.radius) + " m each)"
                                              : plot.title;
    versus_epsilon.x_label = plot.x_label.empty() ? "tolerated collision probability ε" : plot.x_label;
    versus_epsilon.y_label = plot.y_label.empty() ? "safety distance λ [m]" : plot.y_label;
    versus_epsilon.x_log = true;
    versus_epsilon.x_range = {{from, to}};
    versus_epsilon.series = by_epsilon;
    PlotPanel versus_growth;
    versus_growth.title = "No saturation: λ keeps growing, like s√(2 ln(1/ε))";
    versus_growth.x_label = "√(2 ln(1/ε))";
    versus_growth.y_label = "λ [m], corrected Q₁";
    versus_growth.series = by_growth;
    figure.panels = {std::move(versus_epsilon), std::move(versus_growth)};
    const fs::path png = out_dir / plot.file;
    render::WritePlotPng(figure, png);
    files.push_back(png);
  }
  return files;
}

}  // namespace ecaso::sweep
