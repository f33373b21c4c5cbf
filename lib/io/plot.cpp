#include "io/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/cv_drawing.h"

namespace proheart {
namespace {

using detail::kFont;
constexpr double kTickScale = 0.55, kLabelScale = 0.65, kTitleScale = 0.75;

using detail::bgr;

cv::Size text_size(const std::string& s, double scale, int thick = 1) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thick, &base);
}

// Text with its anchor: ax 0 left, 0.5 centre, 1 right; ay 0 top, 0.5 middle, 1 baseline.
void put(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar color, double ax,
         double ay, int thick = 1) {
  const cv::Size sz = text_size(s, scale, thick);
  const cv::Point org(at.x - static_cast<int>(std::lround(ax * sz.width)),
                      at.y + static_cast<int>(std::lround((1.0 - ay) * sz.height)));
  cv::putText(img, s, org, kFont, scale, color, thick, cv::LINE_AA);
}

// Vertical text (reading bottom to top) centred at `centre`.
void put_vertical(cv::Mat& img, const std::string& s, cv::Point centre, double scale, cv::Scalar color) {
  const cv::Size sz = text_size(s, scale);
  cv::Mat t(sz.height + 12, sz.width + 8, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(t, s, cv::Point(4, sz.height + 4), kFont, scale, color, 1, cv::LINE_AA);
  cv::Mat r;
  cv::rotate(t, r, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect roi(centre.x - r.cols / 2, centre.y - r.rows / 2, r.cols, r.rows);
  roi &= cv::Rect(0, 0, img.cols, img.rows);
  r(cv::Rect(0, 0, roi.width, roi.height)).copyTo(img(roi));
}

void dashed_line(cv::Mat& img, cv::Point2d a, cv::Point2d b, cv::Scalar c, int thick, double dash, double gap) {
  const cv::Point2d d = b - a;
  const double len = std::hypot(d.x, d.y);
  if (len == 0) return;
  const cv::Point2d u = d / len;
  for (double s = 0; s < len; s += dash + gap) {
    const double e = std::min(len, s + dash);
    cv::line(img, cv::Point(cvRound(a.x + u.x * s), cvRound(a.y + u.y * s)),
             cv::Point(cvRound(a.x + u.x * e), cvRound(a.y + u.y * e)), c, thick, cv::LINE_AA);
  }
}

struct Frame {
  cv::Rect area;              // plot area in pixels
  double x0, x1, y0, y1;      // data range
  double px(double x) const { return area.x + (x - x0) / (x1 - x0) * area.width; }
  double py(double y) const { return area.y + area.height - (y - y0) / (y1 - y0) * area.height; }
};

// Draws title, axes, grid, y ticks and labels; x ticks if `xticks` non-empty (else categories are
// drawn by the caller). Returns the frame.
Frame draw_axes(cv::Mat& img, const std::string& title, const std::string& xl, const std::string& yl,
                const std::vector<double>& xticks, const std::vector<double>& yticks, int legend_width,
                double x0, double x1) {
  const int W = img.cols, H = img.rows;
  const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1;
  int ytw = 0;
  for (double t : yticks) ytw = std::max(ytw, text_size(format_tick(t, ystep), kTickScale).width);
  const int label_h = text_size("Ag", kLabelScale).height;
  const int tick_h = text_size("0", kTickScale).height;
  const int left = 16 + label_h + 14 + ytw + 10;
  const int top = title.empty() ? 24 : 24 + text_size(title, kTitleScale).height + 22;
  const int bottom = 10 + tick_h + 14 + label_h + 20;
  const int right = legend_width > 0 ? legend_width + 30 : 30;
  Frame f{cv::Rect(left, top, W - left - right, H - top - bottom), x0, x1, yticks.front(), yticks.back()};
  const cv::Scalar black(0, 0, 0), grid(228, 228, 228);
  if (!title.empty()) put(img, title, cv::Point(f.area.x + f.area.width / 2, 22), kTitleScale, black, 0.5, 0, 1);
  for (double t : yticks) {
    const int y = cvRound(f.py(t));
    cv::line(img, cv::Point(f.area.x, y), cv::Point(f.area.x + f.area.width, y), grid, 1, cv::LINE_AA);
    cv::line(img, cv::Point(f.area.x - 6, y), cv::Point(f.area.x, y), black, 1, cv::LINE_AA);
    put(img, format_tick(t, ystep), cv::Point(f.area.x - 10, y), kTickScale, black, 1.0, 0.5);
  }
  const double xstep = xticks.size() > 1 ? xticks[1] - xticks[0] : 1;
  for (double t : xticks) {
    const int x = cvRound(f.px(t));
    cv::line(img, cv::Point(x, f.area.y), cv::Point(x, f.area.y + f.area.height), grid, 1, cv::LINE_AA);
    cv::line(img, cv::Point(x, f.area.y + f.area.height), cv::Point(x, f.area.y + f.area.height + 6), black, 1,
             cv::LINE_AA);
    put(img, format_tick(t, xstep), cv::Point(x, f.area.y + f.area.height + 12), kTickScale, black, 0.5, 0);
  }
  cv::rectangle(img, f.area, black, 1, cv::LINE_AA);
  put(img, xl, cv::Point(f.area.x + f.area.width / 2, H - 14), kLabelScale, black, 0.5, 1.0);
  put_vertical(img, yl, cv::Point(16 + label_h / 2 + 2, f.area.y + f.area.height / 2), kLabelScale, black);
  return f;
}

struct LegendEntry {
  std::string label;
  Rgb color;
  bool dashed = false, marker = false, box = false;
};

int legend_width(const std::vector<LegendEntry>& e) {
  int w = 0;
  for (const auto& l : e) w = std::max(w, text_size(l.label, kTickScale).width);
  return e.empty() ? 0 : w + 56;
}

void draw_legend(cv::Mat& img, const Frame& f, const std::vector<LegendEntry>& entries) {
  if (entries.empty()) return;
  const int x = f.area.x + f.area.width + 20;
  const int row = text_size("Ag", kTickScale).height + 14;
  int y = f.area.y + 8;
  const int w = legend_width(entries);
  cv::rectangle(img, cv::Rect(x - 6, y - 6, w + 4, row * static_cast<int>(entries.size()) + 6),
                cv::Scalar(170, 170, 170), 1, cv::LINE_AA);
  for (const auto& e : entries) {
    const int cy = y + row / 2 - 3;
    const cv::Scalar c = bgr(e.color);
    if (e.box) {
      cv::rectangle(img, cv::Rect(x + 4, cy - 6, 26, 12), c, cv::FILLED, cv::LINE_AA);
    } else if (e.dashed) {
      dashed_line(img, {double(x), double(cy)}, {double(x + 34), double(cy)}, c, 2, 8, 5);
    } else {
      cv::line(img, cv::Point(x, cy), cv::Point(x + 34, cy), c, 2, cv::LINE_AA);
    }
    if (e.marker) cv::circle(img, cv::Point(x + 17, cy), 4, c, cv::FILLED, cv::LINE_AA);
    put(img, e.label, cv::Point(x + 44, cy), kTickScale, cv::Scalar(0, 0, 0), 0, 0.5);
    y += row;
  }
}

void write_png(const cv::Mat& img, const std::filesystem::path& png) {
  AtomicFile out(png);
  PROHEART_REQUIRE(cv::imwrite(out.temp_path().string(), img), png.string(), "output", "cannot write the PNG");
  out.commit();
}

std::pair<double, double> padded(double lo, double hi, double frac) {
  if (hi <= lo) {
    const double d = lo == 0 ? 1.0 : 0.1 * std::abs(lo);
    return {lo - d, hi + d};
  }
  const double d = frac * (hi - lo);
  return {lo - d, hi + d};
}

}  // namespace

Rgb palette_color(std::size_t i) {
  static const Rgb p[] = {{0, 0, 0},       {0, 114, 178}, {213, 94, 0},  {0, 158, 115},
                          {204, 121, 167}, {230, 159, 0}, {86, 180, 233}, {120, 120, 120}};
  return p[i % (sizeof p / sizeof p[0])];
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) throw std::invalid_argument("nice_ticks: bad range");
  if (hi == lo) {
    const double d = lo == 0 ? 1.0 : 0.1 * std::abs(lo);
    lo -= d;
    hi += d;
  }
  target = std::max(target, 2);
  const double raw = (hi - lo) / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * p;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= raw * 0.999) {
      step = m * p;
      break;
    }
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  std::vector<double> t;
  const int n = static_cast<int>(std::lround((last - first) / step));
  for (int i = 0; i <= n; ++i) {
    double v = first + i * step;
    if (std::abs(v) < 1e-12 * step) v = 0;  // no "-0"
    t.push_back(v);
  }
  return t;
}

std::string format_tick(double value, double step) {
  int decimals = 0;
  const double a = std::abs(step);
  while (decimals < 6 && std::abs(a * std::pow(10.0, decimals) - std::round(a * std::pow(10.0, decimals))) > 1e-6)
    ++decimals;
  char buf[64];
  if (std::abs(value) < 0.5 * std::pow(10.0, -decimals)) value = 0;
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

void write_line_plot(const LinePlot& plot, const std::filesystem::path& png) {
  double xl = std::numeric_limits<double>::infinity(), xh = -xl, yl = xl, yh = -xl;
  for (const auto& s : plot.series) {
    PROHEART_REQUIRE(s.x.size() == s.y.size(), png.string(), "plot",
                     "series \"" << s.label << "\": " << s.x.size() << " x for " << s.y.size() << " y");
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        xl = std::min(xl, s.x[i]), xh = std::max(xh, s.x[i]);
        yl = std::min(yl, s.y[i]), yh = std::max(yh, s.y[i]);
      }
  }
  PROHEART_REQUIRE(std::isfinite(xl), png.string(), "plot", "no finite data point to plot");
  for (const auto& m : plot.markers) xl = std::min(xl, m.x), xh = std::max(xh, m.x);
  if (plot.zero_line) yl = std::min(yl, 0.0), yh = std::max(yh, 0.0);
  const auto [ya, yb] = padded(yl, yh, 0.04);
  const std::vector<double> yt = nice_ticks(ya, yb, 6);
  const std::vector<double> xt = nice_ticks(xl, xh, 8);
  std::vector<LegendEntry> legend;
  for (const auto& s : plot.series)
    if (!s.label.empty()) legend.push_back({s.label, s.color, s.dashed, s.markers, false});
  cv::Mat img(plot.height, plot.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const Frame f = draw_axes(img, plot.title, plot.x_label, plot.y_label, xt, yt, legend_width(legend), xt.front(),
                            xt.back());
  if (plot.zero_line && yt.front() < 0 && yt.back() > 0)
    cv::line(img, cv::Point(f.area.x, cvRound(f.py(0))), cv::Point(f.area.x + f.area.width, cvRound(f.py(0))),
             cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  // Markers, labels staggered when they would overlap.
  const int th = text_size("Ag", kTickScale).height;
  std::vector<int> right_end;  // per row
  for (const auto& m : plot.markers) {
    const int x = cvRound(f.px(m.x));
    dashed_line(img, {double(x), double(f.area.y)}, {double(x), double(f.area.y + f.area.height)}, bgr(m.color), 1,
                6, 4);
    const int w = text_size(m.label, kTickScale).width;
    int lx = x + 5;
    if (lx + w > f.area.x + f.area.width - 4) lx = x - 5 - w;
    std::size_t row = 0;
    while (row < right_end.size() && lx < right_end[row] + 6) ++row;
    if (row == right_end.size()) right_end.push_back(0);
    right_end[row] = lx + w;
    const int ly = f.area.y + 6 + static_cast<int>(row) * (th + 8);
    cv::rectangle(img, cv::Rect(lx - 2, ly - 2, w + 4, th + 6), cv::Scalar(255, 255, 255), cv::FILLED);
    put(img, m.label, cv::Point(lx, ly), kTickScale, bgr(m.color), 0, 0);
  }
  for (const auto& s : plot.series) {
    const cv::Scalar c = bgr(s.color);
    for (std::size_t i = 0; i + 1 < s.x.size(); ++i) {
      if (!(std::isfinite(s.y[i]) && std::isfinite(s.y[i + 1]) && std::isfinite(s.x[i]) && std::isfinite(s.x[i + 1])))
        continue;
      const cv::Point2d a(f.px(s.x[i]), f.py(s.y[i])), b(f.px(s.x[i + 1]), f.py(s.y[i + 1]));
      if (s.dashed)
        dashed_line(img, a, b, c, 2, 9, 6);
      else
        cv::line(img, cv::Point(cvRound(a.x), cvRound(a.y)), cv::Point(cvRound(b.x), cvRound(b.y)), c, 2,
                 cv::LINE_AA);
    }
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.y[i]) && std::isfinite(s.x[i]))
          cv::circle(img, cv::Point(cvRound(f.px(s.x[i])), cvRound(f.py(s.y[i]))), 4, c, cv::FILLED, cv::LINE_AA);
  }
  draw_legend(img, f, legend);
  write_png(img, png);
}

void write_bar_plot(const BarPlot& plot, const std::filesystem::path& png) {
  const std::size_t C = plot.categories.size();
  PROHEART_REQUIRE(C > 0 && !plot.series.empty(), png.string(), "plot", "no categories or no series");
  double yl = 0, yh = 0;
  bool any = false;
  for (const auto& s : plot.series) {
    PROHEART_REQUIRE(s.values.size() == C, png.string(), "plot",
                     "series \"" << s.label << "\": " << s.values.size() << " values for " << C << " categories");
    for (double v : s.values)
      if (std::isfinite(v)) yl = std::min(yl, v), yh = std::max(yh, v), any = true;
  }
  PROHEART_REQUIRE(any, png.string(), "plot", "no finite value to plot");
  const auto [ya, yb] = padded(yl, yh, 0.04);
  const std::vector<double> yt = nice_ticks(yl < 0 ? ya : 0.0, yh > 0 ? yb : 0.0, 6);
  std::vector<LegendEntry> legend;
  for (const auto& s : plot.series)
    if (!s.label.empty()) legend.push_back({s.label, s.color, false, false, true});
  cv::Mat img(plot.height, plot.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const Frame f = draw_axes(img, plot.title, plot.x_label, plot.y_label, {}, yt, legend_width(legend), 0.0,
                            static_cast<double>(C));
  const cv::Scalar black(0, 0, 0);
  const double slot = static_cast<double>(f.area.width) / static_cast<double>(C);
  const double bar = 0.8 * slot / static_cast<double>(plot.series.size());
  const int y0 = cvRound(f.py(0));
  for (std::size_t c = 0; c < C; ++c) {
    const double cx = f.area.x + (c + 0.5) * slot;
    cv::line(img, cv::Point(cvRound(cx), f.area.y + f.area.height), cv::Point(cvRound(cx), f.area.y + f.area.height + 6),
             black, 1, cv::LINE_AA);
    put(img, plot.categories[c], cv::Point(cvRound(cx), f.area.y + f.area.height + 12), kTickScale, black, 0.5, 0);
    for (std::size_t s = 0; s < plot.series.size(); ++s) {
      const double v = plot.series[s].values[c];
      if (!std::isfinite(v)) continue;
      const double left = cx - 0.4 * slot + s * bar;
      const int yv = cvRound(f.py(v));
      cv::Rect r(cv::Point(cvRound(left + 1), std::min(y0, yv)), cv::Point(cvRound(left + bar - 1), std::max(y0, yv)));
      cv::rectangle(img, r, bgr(plot.series[s].color), cv::FILLED, cv::LINE_AA);
    }
  }
  if (yt.front() < 0 && yt.back() > 0)
    cv::line(img, cv::Point(f.area.x, y0), cv::Point(f.area.x + f.area.width, y0), black, 1, cv::LINE_AA);
  draw_legend(img, f, legend);
  write_png(img, png);
}

}  // namespace proheart
