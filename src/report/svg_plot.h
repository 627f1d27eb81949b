// Minimal, dependency-free SVG line charts for the report's figures: axes
// with "nice" ticks, several series, optional vertical markers and a legend.
// Output is deterministic text (fixed number formatting), so the same data
// gives the same file.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace pf {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color = "#1f77b4";
  double width = 1.5;
  double opacity = 1.0;
  bool dashed = false;
  // Spikes may leave the plot: only the 2nd..98th percentile of this
  // series sets the y range (e.g. per-episode values under their moving
  // average, which stays fully visible).
  bool robust = false;
  // A dot (radius `width`) at each point instead of a line: a scatter.
  bool dots = false;
};

struct VMarker {
  double x;
  std::string label;
};

// A magnified view of a window of the data, drawn in a corner of the plot
// (the one with the fewest points), with the window outlined on the plot.
struct Inset {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // the window, in data units
  std::string label;                      // e.g. "x10"
  bool active() const { return x1 > x0 && y1 > y0; }
};

struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  std::vector<VMarker> markers;
  int width = 720, height = 240;
  bool equal_aspect = false;  // same scale on both axes (paths in x-y)
  bool legend = true;
  bool legend_outside = true;  // in a column right of the plot, never over the data (else top right inside)
  // A fixed y range (both finite), e.g. 0..100 % so that one failed track
  // out of ten does not fill the plot; otherwise the data's.
  double y_lo = std::numeric_limits<double>::quiet_NaN(), y_hi = std::numeric_limits<double>::quiet_NaN();
  Inset inset{};  // none unless active()
};

// A coordinate or length as SVG text: two decimals, so the same data gives
// the same file (also for the figures drawn without a PlotSpec).
std::string SvgNumber(double v);

// The chart as an <svg> element (no XML prolog), for inlining in HTML.
std::string RenderSvg(const PlotSpec& spec);
// A standalone SVG file's content.
std::string SvgFile(const PlotSpec& spec);

// A grid of coloured cells, one panel per entry of `panels` side by side on
// shared axes (e.g. one per controller): each cell's colour runs from red
// (worst) over yellow to green (best) between lo and hi, and it shows its
// label. Grey cells have no value (NaN).
struct HeatmapPanel {
  std::string title;
  std::vector<std::vector<double>> values;        // [row][column]; row 0 at the bottom
  std::vector<std::vector<std::string>> labels;   // the same shape, or empty
};

struct HeatmapSpec {
  std::string title, x_label, y_label;
  std::vector<std::string> x_ticks, y_ticks;  // column and row names
  std::vector<HeatmapPanel> panels;
  double lo = 0.0, hi = 1.0;                  // the colour scale's range
  bool high_is_good = true;                   // false: lo is green (e.g. an error)
  std::string scale_label;                    // says what the colours mean
  int cell_width = 46, cell_height = 26;      // [px]
};

std::string HeatmapSvgFile(const HeatmapSpec& spec);

// The q-quantile (q clamped to 0..1) of the finite values, interpolated as
// Quantile (report/seed_stats.h); NaN if none is finite.
double FiniteQuantile(std::vector<double> v, double q);

// Centred moving average over `window` points (shrinking at the ends).
std::vector<double> MovingAverage(const std::vector<double>& v, int window);

}  // namespace pf
