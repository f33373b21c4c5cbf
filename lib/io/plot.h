#pragma once
// Publication-style 2D plots (line plots and grouped bar charts) drawn with OpenCV and written
// as PNG: white background, axes with ticks at round numbers, axis labels with units, a legend
// beside the plot, optional vertical markers (ED/ES). Text is Hershey Simplex (ASCII only: write
// "deg", "mm^3"), anti-aliased.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace proheart {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// A colour-blind-safe palette (Okabe-Ito, black first); index modulo its size.
Rgb palette_color(std::size_t i);

struct PlotSeries {
  std::string label;       ///< legend entry (empty: not in the legend)
  std::vector<double> x;   ///< abscissae, same size as y
  std::vector<double> y;   ///< ordinates; non-finite values break the line
  Rgb color;
  bool dashed = false;
  bool markers = true;     ///< a dot at each data point
};

/// A vertical marker line across the plot (e.g. ED, ES) with a label at its top.
struct PlotMarker {
  double x = 0;
  std::string label;
  Rgb color{110, 110, 110};
};

struct LinePlot {
  std::string title;
  std::string x_label;     ///< with unit, e.g. "Time (ms)"
  std::string y_label;     ///< with unit, e.g. "LV volume (ml)"
  std::vector<PlotSeries> series;
  std::vector<PlotMarker> markers;
  bool zero_line = false;  ///< draw a thin horizontal line at y = 0 if it is in range
  int width = 1000;        ///< pixels
  int height = 600;
};

struct BarSeries {
  std::string label;
  std::vector<double> values;  ///< one per category; non-finite: no bar
  Rgb color;
};

/// Grouped bars: one group per category, one bar per series.
struct BarPlot {
  std::string title, x_label, y_label;
  std::vector<std::string> categories;
  std::vector<BarSeries> series;
  int width = 1000;
  int height = 600;
};

/// Ticks at round numbers (1, 2, 2.5 or 5 times a power of ten) covering [lo, hi] with about
/// `target` intervals: the first tick <= lo, the last >= hi, equally spaced. lo == hi is
/// widened. Throws std::invalid_argument if lo or hi is not finite or lo > hi.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// Tick label with as many decimals as the tick step needs ("0.25", "100", "-5").
std::string format_tick(double value, double step);

/// Draws the plot and writes it as PNG through AtomicFile. Throws InputError (field "plot") if
/// no series has a finite point or sizes mismatch.
void write_line_plot(const LinePlot& plot, const std::filesystem::path& png);
void write_bar_plot(const BarPlot& plot, const std::filesystem::path& png);

}  // namespace proheart
