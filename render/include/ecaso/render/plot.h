// Publication plots of experiment results: line and scatter panels with error bars, written as
// PNG through PLplot's cairo driver. Plain data in, file out; no knowledge of sweeps or missions.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ecaso::render {

/// One curve or point set. Error bars are drawn where the bounds are given (same length as x/y).
struct PlotSeries {
  std::string label;  ///< legend text; empty keeps the series out of the legend
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> y_low, y_high;  ///< optional vertical error bars
  std::vector<double> x_low, x_high;  ///< optional horizontal error bars
  bool draw_line = true;
  bool draw_markers = true;
  int color = -1;       ///< index into the palette; -1 picks the series' position
  int line_style = 1;   ///< PLplot line style: 1 solid, 2 short dashes, 3 long dashes, ...
  int marker = -1;      ///< PLplot Hershey symbol code; -1 picks one per color
  double line_width = 2.0;
};

/// A straight reference line in data coordinates (y = x on a calibration plot, say).
struct ReferenceLine {
  std::string label;
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  int line_style = 2;
};

/// kAuto puts the legend in the corner where it hides the least data, and raises an auto-fitted
/// y axis to make room above the data when every corner would hide some.
enum class LegendPlacement { kAuto, kTopLeft, kTopRight, kBottomLeft, kBottomRight };

struct PlotPanel {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool x_log = false;  ///< base-10 axis; non-positive values are left out
  bool y_log = false;
  /// Axis ranges in data units. Absent means fitted to the data (and error bars) with a margin.
  /// A range with min > max reverses the axis (Fig. 3 runs epsilon from 1e-1 down to 1e-7).
  std::optional<std::pair<double, double>> x_range;
  std::optional<std::pair<double, double>> y_range;
  std::vector<PlotSeries> series;
  std::vector<ReferenceLine> references;
  LegendPlacement legend = LegendPlacement::kAuto;
};

struct Figure {
  std::vector<PlotPanel> panels;  ///< laid out side by side, left to right
  int panel_width_px = 760;
  int height_px = 560;
};

/// The palette: Okabe-Ito colours, distinguishable with the common colour-vision deficiencies.
int PaletteSize();

/// Writes the figure as PNG. Throws std::runtime_error when a panel has nothing drawable or the
/// file cannot be written.
void WritePlotPng(const Figure& figure, const std::filesystem::path& path);

}  // namespace ecaso::render
