// PLplot drawing of render/plot.h figures. PLplot keeps global state per stream, so each figure
// gets its own stream object and is finished before the next one starts.
#include "ecaso/render/plot.h"
#include "legend_placement.h"

#include <plplot/plstream.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace ecaso::render {
namespace {

struct Rgb {
  int r, g, b;
};

// Okabe-Ito, with black last so the first seven series are coloured.
constexpr std::array<Rgb, 8> kPalette = {{{0, 114, 178},
                                         {213, 94, 0},
                                         {0, 158, 115},
                                         {204, 121, 167},
                                         {230, 159, 0},
                                         {86, 180, 233},
                                         {120, 94, 20},
                                         {0, 0, 0}}};
// cmap0 slots: 0 background, 1 axes and text, 2 grid, then the palette.
constexpr int kBackground = 0;
constexpr int kInk = 1;
constexpr int kGrid = 2;
constexpr int kFirstSeriesColor = 3;

// Marker glyphs drawn with plstring; the legend uses the same strings so it matches the plot.
constexpr std::array<const char*, 8> kMarkers = {"●", "■", "▲", "◆", "▼", "✖", "✚", "★"};
constexpr double kMarkerScale = 0.6;
constexpr double kTextScale = 0.95;

struct Range {
  double low = std::numeric_limits<double>::infinity();
  double high = -std::numeric_limits<double>::infinity();
  void Add(double value) {
    if (!std::isfinite(value)) return;
    low = std::min(low, value);
    high = std::max(high, value);
  }
  bool Valid() const { return low <= high; }
};

// Data to plot coordinates: PLplot's log axes expect log10 values.
std::optional<double> ToAxis(double value, bool log_axis) {
  if (!std::isfinite(value)) return std::nullopt;
  if (!log_axis) return value;
  if (value <= 0.0) return std::nullopt;
  return std::log10(value);
}

std::pair<double, double> AxisLimits(const std::optional<std::pair<double, double>>& requested, const Range& data,
                                     bool log_axis) {
  if (requested) {
    const auto low = ToAxis(requested->first, log_axis);
    const auto high = ToAxis(requested->second, log_axis);
    if (!low || !high || *low == *high) throw std::runtime_error("plot axis range is empty or not positive on a log axis");
    return {*low, *high};
  }
  if (!data.Valid()) throw std::runtime_error("plot panel has no drawable data");
  double low = data.low;
  double high = data.high;
  if (high - low < 1e-12 * std::max(1.0, std::abs(high))) {
    const double pad = log_axis ? 0.5 : std::max(0.5, 0.1 * std::abs(high));
    return {low - pad, high + pad};
  }
  const double margin = 0.06 * (high - low);
  return {low - margin, high + margin};
}

void AddSeriesToRanges(const PlotPanel& panel, Range& x_range, Range& y_range) {
  auto add = [](Range& range, const std::vector<double>& values, bool log_axis) {
    for (double value : values)
      if (auto axis = ToAxis(value, log_axis)) range.Add(*axis);
  };
  for (const auto& series : panel.series) {
    add(x_range, series.x, panel.x_log);
    add(x_range, series.x_low, panel.x_log);
    add(x_range, series.x_high, panel.x_log);
    add(y_range, series.y, panel.y_log);
    add(y_range, series.y_low, panel.y_log);
    add(y_range, series.y_high, panel.y_log);
  }
}

int SeriesColor(const PlotSeries& series, std::size_t position) {
  const int index = series.color >= 0 ? series.color : static_cast<int>(position);
  return kFirstSeriesColor + index % static_cast<int>(kPalette.size());
}

const char* SeriesMarker(const PlotSeries& series, std::size_t position) {
  const int index = series.marker >= 0 ? series.marker : (series.color >= 0 ? series.color : static_cast<int>(position));
  return kMarkers[static_cast<std::size_t>(index) % kMarkers.size()];
}

// Error-bar ends outside a log axis's domain are clamped to the axis edge instead of dropped,
// so a CI reaching zero still shows.
double ClampedAxis(double value, bool log_axis, double edge) {
  if (auto axis = ToAxis(value, log_axis)) return *axis;
  return edge;
}

void DrawSeries(plstream& pls, const PlotPanel& panel, const PlotSeries& series, std::size_t position,
                double x_edge, double y_edge) {
  const int color = SeriesColor(series, position);
  pls.col0(color);
  pls.width(series.line_width);
  std::vector<double> xs, ys;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
    const auto x = ToAxis(series.x[i], panel.x_log);
    const auto y = ToAxis(series.y[i], panel.y_log);
    if (!x || !y) continue;
    xs.push_back(*x);
    ys.push_back(*y);
    kept.push_back(i);
  }
  if (xs.empty()) return;
  const bool has_y_bars = series.y_low.size() == series.y.size() && series.y_high.size() == series.y.size();
  const bool has_x_bars = series.x_low.size() == series.x.size() && series.x_high.size() == series.x.size();
  pls.width(1.2);
  pls.lsty(1);
  if (has_y_bars) {
    std::vector<double> low, high;
    for (std::size_t i : kept) {
      low.push_back(ClampedAxis(series.y_low[i], panel.y_log, y_edge));
      high.push_back(ClampedAxis(series.y_high[i], panel.y_log, y_edge));
    }
    pls.erry(static_cast<PLINT>(xs.size()), xs.data(), low.data(), high.data());
  }
  if (has_x_bars) {
    std::vector<double> low, high;
    for (std::size_t i : kept) {
      low.push_back(ClampedAxis(series.x_low[i], panel.x_log, x_edge));
      high.push_back(ClampedAxis(series.x_high[i], panel.x_log, x_edge));
    }
    pls.errx(static_cast<PLINT>(xs.size()), low.data(), high.data(), ys.data());
  }
  pls.width(series.line_width);
  if (series.draw_line && xs.size() > 1) {
    pls.lsty(series.line_style);
    pls.line(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
    pls.lsty(1);
  }
  if (series.draw_markers) {
    pls.schr(0.0, kMarkerScale);
    pls.string(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), SeriesMarker(series, position));
    pls.schr(0.0, kTextScale);
  }
}

void DrawLegend(plstream& pls, const PlotPanel& panel, LegendPlacement placement) {
  std::vector<PLINT> options, text_colors, line_colors, line_styles, symbol_colors, symbol_numbers, box_colors,
      box_patterns;
  std::vector<PLFLT> line_widths, symbol_scales, box_scales, box_line_widths;
  std::vector<const char*> texts, symbols;
  for (std::size_t i = 0; i < panel.series.size(); ++i) {
    const auto& series = panel.series[i];
    if (series.label.empty()) continue;
    PLINT option = 0;
    if (series.draw_line) option |= PL_LEGEND_LINE;
    if (series.draw_markers) option |= PL_LEGEND_SYMBOL;
    options.push_back(option);
    texts.push_back(series.label.c_str());
    text_colors.push_back(kInk);
    line_colors.push_back(SeriesColor(series, i));
    line_styles.push_back(series.line_style);
    line_widths.push_back(series.line_width);
    symbol_colors.push_back(SeriesColor(series, i));
    symbol_scales.push_back(kMarkerScale / kTextScale);
    symbol_numbers.push_back(1);
    symbols.push_back(SeriesMarker(series, i));
    box_colors.push_back(0);
    box_patterns.push_back(0);
    box_scales.push_back(0.0);
    box_line_widths.push_back(0.0);
  }
  for (const auto& reference : panel.references) {
    if (reference.label.empty()) continue;
    options.push_back(PL_LEGEND_LINE);
    texts.push_back(reference.label.c_str());
    text_colors.push_back(kInk);
    line_colors.push_back(kInk);
    line_styles.push_back(reference.line_style);
    line_widths.push_back(1.5);
    symbol_colors.push_back(kInk);
    symbol_scales.push_back(1.0);
    symbol_numbers.push_back(0);
    symbols.push_back("");
    box_colors.push_back(0);
    box_patterns.push_back(0);
    box_scales.push_back(0.0);
    box_line_widths.push_back(0.0);
  }
  if (texts.empty()) return;
  PLINT position = PL_POSITION_INSIDE | PL_POSITION_VIEWPORT;
  switch (placement) {
    case LegendPlacement::kAuto:
    case LegendPlacement::kTopLeft: position |= PL_POSITION_TOP | PL_POSITION_LEFT; break;
    case LegendPlacement::kTopRight: position |= PL_POSITION_TOP | PL_POSITION_RIGHT; break;
    case LegendPlacement::kBottomLeft: position |= PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
    case LegendPlacement::kBottomRight: position |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
  }
  PLFLT width = 0.0, height = 0.0;
  pls.width(1.0);
  pls.legend(&width, &height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.02, 0.02, 0.08, kBackground,
             kInk, 1, 0, 0, static_cast<PLINT>(texts.size()), options.data(), 1.0, 0.75, 1.9, 0.0, text_colors.data(),
             texts.data(), box_colors.data(), box_patterns.data(), box_scales.data(), box_line_widths.data(),
             line_colors.data(), line_styles.data(), line_widths.data(), symbol_colors.data(), symbol_scales.data(),
             symbol_numbers.data(), symbols.data());
}

// Everything a legend could hide, in axis coordinates: markers, error-bar ends, and points along
// each line and reference line.
std::vector<std::pair<double, double>> DrawnPoints(const PlotPanel& panel) {
  std::vector<std::pair<double, double>> points;
  constexpr int kSamplesPerSegment = 12;
  auto add_segment = [&](double x0, double y0, double x1, double y1) {
    for (int i = 0; i <= kSamplesPerSegment; ++i) {
      const double f = static_cast<double>(i) / kSamplesPerSegment;
      points.emplace_back(x0 + f * (x1 - x0), y0 + f * (y1 - y0));
    }
  };
  for (const auto& series : panel.series) {
    std::optional<std::pair<double, double>> previous;
    for (std::size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
      const auto x = ToAxis(series.x[i], panel.x_log);
      const auto y = ToAxis(series.y[i], panel.y_log);
      if (!x || !y) continue;
      points.emplace_back(*x, *y);
      for (const auto* bound : {&series.y_low, &series.y_high})
        if (bound->size() == series.y.size())
          if (auto end = ToAxis((*bound)[i], panel.y_log)) add_segment(*x, *y, *x, *end);
      if (series.draw_line && previous) add_segment(previous->first, previous->second, *x, *y);
      previous = std::make_pair(*x, *y);
    }
  }
  for (const auto& reference : panel.references) {
    const auto x0 = ToAxis(reference.x0, panel.x_log), y0 = ToAxis(reference.y0, panel.y_log);
    const auto x1 = ToAxis(reference.x1, panel.x_log), y1 = ToAxis(reference.y1, panel.y_log);
    if (x0 && y0 && x1 && y1) add_segment(*x0, *y0, *x1, *y1);
  }
  return points;
}

int LegendEntries(const PlotPanel& panel) {
  int entries = 0;
  for (const auto& series : panel.series) entries += series.label.empty() ? 0 : 1;
  for (const auto& reference : panel.references) entries += reference.label.empty() ? 0 : 1;
  return entries;
}

// In characters, not bytes: labels carry UTF-8 (sigma, subscripts).
std::size_t LongestLegendLabel(const PlotPanel& panel) {
  auto characters = [](const std::string& text) {
    return static_cast<std::size_t>(
        std::count_if(text.begin(), text.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
  };
  std::size_t longest = 0;
  for (const auto& series : panel.series) longest = std::max(longest, characters(series.label));
  for (const auto& reference : panel.references) longest = std::max(longest, characters(reference.label));
  return longest;
}

constexpr double kViewportLeft = 0.15, kViewportRight = 0.96, kViewportBottom = 0.15, kViewportTop = 0.91;

void DrawPanel(plstream& pls, const PlotPanel& panel) {
  Range x_data, y_data;
  AddSeriesToRanges(panel, x_data, y_data);
  for (const auto& reference : panel.references) {
    if (auto x = ToAxis(reference.x0, panel.x_log)) x_data.Add(*x);
    if (auto x = ToAxis(reference.x1, panel.x_log)) x_data.Add(*x);
  }
  const auto [x_min, x_max] = AxisLimits(panel.x_range, x_data, panel.x_log);
  auto [y_min, y_max] = AxisLimits(panel.y_range, y_data, panel.y_log);

  pls.adv(0);
  pls.vpor(kViewportLeft, kViewportRight, kViewportBottom, kViewportTop);

  LegendPlacement placement = panel.legend;
  if (placement == LegendPlacement::kAuto && LegendEntries(panel) > 0) {
    // The legend's size in fractions of the axes, from the character height PLplot will use:
    // legend() is called with text scale 0.75 and 1.9 character heights per entry.
    PLFLT default_mm = 0.0, character_mm = 0.0;
    pls.gchr(default_mm, character_mm);
    PLFLT page_left = 0.0, page_right = 0.0, page_bottom = 0.0, page_top = 0.0;
    pls.gspa(page_left, page_right, page_bottom, page_top);
    const double axes_height_mm = (kViewportTop - kViewportBottom) * (page_top - page_bottom);
    const double axes_width_mm = (kViewportRight - kViewportLeft) * (page_right - page_left);
    const double entry_mm = 1.9 * 0.75 * character_mm;
    const double box_height = std::min(0.95, (LegendEntries(panel) * entry_mm + 2.0 * character_mm) / axes_height_mm);
    const double box_width = std::min(
        0.95, (4.0 * character_mm + 0.75 * 0.6 * character_mm * static_cast<double>(LongestLegendLabel(panel))) / axes_width_mm);
    std::vector<std::pair<double, double>> points = DrawnPoints(panel);
    for (auto& [x, y] : points) {
      x = (x - x_min) / (x_max - x_min);
      y = (y - y_min) / (y_max - y_min);
    }
    const internal::LegendChoice choice = internal::LeastCrowdedCorner(points, box_width, box_height);
    placement = choice.corner;
    const double room = 1.0 - box_height - 0.03;
    if (choice.covered > 0 && !panel.y_range && y_max > y_min && room > 0.2) {
      // Every corner hides data: raise the top so that the data end below a top-corner legend,
      // on the side where the legend hid less.
      double data_top = 0.0;
      for (const auto& point : points) data_top = std::max(data_top, point.second);
      y_max = y_min + (y_max - y_min) * data_top / room;
      int covered_left = 0, covered_right = 0;
      for (const auto& [x, y] : points) {
        if (y < 1.0 - box_height) continue;
        covered_left += x <= box_width ? 1 : 0;
        covered_right += x >= 1.0 - box_width ? 1 : 0;
      }
      placement = covered_right < covered_left ? LegendPlacement::kTopRight : LegendPlacement::kTopLeft;
    }
  }
  pls.wind(x_min, x_max, y_min, y_max);
  const std::string x_options = panel.x_log ? "bcnstl" : "bcnst";
  const std::string y_options = panel.y_log ? "bcnstvl" : "bcnstv";
  pls.col0(kGrid);
  pls.width(0.6);
  pls.box(panel.x_log ? "gl" : "g", 0.0, 0, panel.y_log ? "gl" : "g", 0.0, 0);

  for (const auto& reference : panel.references) {
    const auto x0 = ToAxis(reference.x0, panel.x_log);
    const auto y0 = ToAxis(reference.y0, panel.y_log);
    const auto x1 = ToAxis(reference.x1, panel.x_log);
    const auto y1 = ToAxis(reference.y1, panel.y_log);
    if (!x0 || !y0 || !x1 || !y1) continue;
    pls.col0(kInk);
    pls.width(1.5);
    pls.lsty(reference.line_style);
    pls.join(*x0, *y0, *x1, *y1);
    pls.lsty(1);
  }
  const double x_edge = std::min(x_min, x_max);
  const double y_edge = std::min(y_min, y_max);
  for (std::size_t i = 0; i < panel.series.size(); ++i) DrawSeries(pls, panel, panel.series[i], i, x_edge, y_edge);

  pls.col0(kInk);
  pls.width(1.0);
  pls.box(x_options.c_str(), 0.0, 0, y_options.c_str(), 0.0, 0);
  pls.lab(panel.x_label.c_str(), panel.y_label.c_str(), panel.title.c_str());
  DrawLegend(pls, panel, placement);
}

}  // namespace

int PaletteSize() { return static_cast<int>(kPalette.size()); }

void WritePlotPng(const Figure& figure, const std::filesystem::path& path) {
  if (figure.panels.empty()) throw std::runtime_error("figure " + path.string() + " has no panels");
  // Validate every panel before PLplot opens the file, so a bad figure leaves no half-written PNG.
  for (const auto& panel : figure.panels) {
    Range x_data, y_data;
    AddSeriesToRanges(panel, x_data, y_data);
    if ((!panel.x_range && !x_data.Valid()) || (!panel.y_range && !y_data.Valid()))
      throw std::runtime_error("figure " + path.string() + ": panel '" + panel.title + "' has no drawable data");
  }
  const int panel_count = static_cast<int>(figure.panels.size());
  auto pls = std::make_unique<plstream>();
  pls->sdev("pngcairo");
  pls->sfnam(path.c_str());
  pls->spage(0.0, 0.0, figure.panel_width_px * panel_count, figure.height_px, 0, 0);
  pls->scmap0n(kFirstSeriesColor + static_cast<int>(kPalette.size()));
  pls->scol0(kBackground, 255, 255, 255);
  pls->scol0(kInk, 0, 0, 0);
  pls->scol0(kGrid, 225, 225, 225);
  for (std::size_t i = 0; i < kPalette.size(); ++i)
    pls->scol0(kFirstSeriesColor + static_cast<int>(i), kPalette[i].r, kPalette[i].g, kPalette[i].b);
  pls->init();
  pls->ssub(panel_count, 1);
  pls->schr(0.0, kTextScale);
  for (const auto& panel : figure.panels) DrawPanel(*pls, panel);
  pls.reset();  // the stream's destructor finishes and closes the PNG
  std::error_code error;
  if (!std::filesystem::exists(path, error) || std::filesystem::file_size(path, error) == 0)
    throw std::runtime_error("PLplot did not write " + path.string());
}

}  // namespace ecaso::render
