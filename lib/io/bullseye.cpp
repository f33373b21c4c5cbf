#include "io/bullseye.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/cv_drawing.h"

namespace proheart {
namespace {

using detail::kFont;
constexpr int kShift = 4;  // fractional bits of the drawing coordinates
constexpr double kSub = 1 << kShift;

using detail::bgr;

cv::Point sub(double x, double y) { return {cvRound(x * kSub), cvRound(y * kSub)}; }

// Text anchored at `at`: ax 0 left, 0.5 centre, 1 right; ay 0 top, 0.5 middle, 1 bottom.
void put(cv::Mat& img, const std::string& s, cv::Point2d at, double scale, cv::Scalar color, double ax, double ay,
         int thick = 1) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, thick, &base);
  const cv::Point org(cvRound(at.x - ax * sz.width), cvRound(at.y + (1.0 - ay) * sz.height));
  cv::putText(img, s, org, kFont, scale, color, thick, cv::LINE_AA);
}

// Point at `deg` counter-clockwise from the 3 o'clock direction (y down in the image).
cv::Point2d polar(double cx, double cy, double r, double deg) {
  const double a = deg * M_PI / 180.0;
  return {cx + r * std::cos(a), cy - r * std::sin(a)};
}

struct Sector {
  int segment;            // 1..17
  double r0, r1;          // fractions of R
  double a0, a1;          // degrees, a0 < a1 (the apex disc: 0, 360)
};

std::vector<Sector> sectors() {
  std::vector<Sector> s;
  for (int k = 0; k < 6; ++k) {  // 1 anterior at 90 degrees, then counter-clockwise
    const double c = 90.0 + 60.0 * k;
    s.push_back({1 + k, 0.75, 1.0, c - 30, c + 30});
    s.push_back({7 + k, 0.5, 0.75, c - 30, c + 30});
  }
  for (int k = 0; k < 4; ++k) {
    const double c = 90.0 + 90.0 * k;
    s.push_back({13 + k, 0.25, 0.5, c - 45, c + 45});
  }
  s.push_back({17, 0.0, 0.25, 0, 360});
  return s;
}

std::string format_value(double v, int decimals) {
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0;  // no "-0.0"
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

double luminance(const Rgb& c) { return 0.299 * c.r + 0.587 * c.g + 0.114 * c.b; }

}  // namespace

Rgb bullseye_color(BullseyeScale scale, double u) {
  struct Anchor {
    double u, r, g, b;
  };
  // Diverging: dark blue - light blue - near white - light red - dark red. Sequential: a
  // perceptually ordered dark purple - blue - teal - green - yellow.
  static const Anchor div[] = {{0.0, 5, 48, 97}, {0.25, 67, 147, 195}, {0.5, 247, 247, 247},
                               {0.75, 214, 96, 77}, {1.0, 103, 0, 31}};
  static const Anchor seq[] = {{0.0, 68, 1, 84}, {0.25, 59, 82, 139}, {0.5, 33, 145, 140},
                               {0.75, 94, 201, 98}, {1.0, 253, 231, 37}};
  const Anchor* a = scale == BullseyeScale::diverging ? div : seq;
  if (!std::isfinite(u)) u = 0.5;
  u = std::clamp(u, 0.0, 1.0);
  int k = 0;
  while (k < 3 && u > a[k + 1].u) ++k;
  const double w = (u - a[k].u) / (a[k + 1].u - a[k].u);
  auto mix = [&](double x, double y) { return static_cast<std::uint8_t>(std::lround((1 - w) * x + w * y)); };
  return {mix(a[k].r, a[k + 1].r), mix(a[k].g, a[k + 1].g), mix(a[k].b, a[k + 1].b)};
}

BullseyeLayout write_bullseye(const BullseyePlot& p, const std::filesystem::path& png) {
  PROHEART_REQUIRE(p.width >= 600 && p.height >= 500, png.string(), "bullseye",
                   "size " << p.width << " x " << p.height << " px; expected at least 600 x 500");
  PROHEART_REQUIRE(std::isfinite(p.vmin) == std::isfinite(p.vmax), png.string(), "bullseye",
                   "give both ends of the colour range or neither");
  BullseyeLayout L;
  // Colour range.
  if (std::isfinite(p.vmin)) {
    PROHEART_REQUIRE(p.vmin < p.vmax, png.string(), "bullseye",
                     "colour range [" << p.vmin << ", " << p.vmax << "]: expected vmin < vmax");
    L.vmin = p.vmin, L.vmax = p.vmax;
  } else {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : p.values)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (!std::isfinite(lo)) lo = 0, hi = 1;
    std::vector<double> t;
    if (p.scale == BullseyeScale::diverging) {
      double m = std::max(std::abs(lo), std::abs(hi));
      if (m == 0) m = 1;
      t = nice_ticks(-m, m, 6);
    } else {
      t = nice_ticks(lo, hi, 5);
    }
    L.vmin = t.front(), L.vmax = t.back();
  }
  auto fraction = [&](double v) { return (v - L.vmin) / (L.vmax - L.vmin); };

  const int W = p.width, H = p.height;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), edge(70, 70, 70), grey(90, 90, 90);
  // Title block.
  put(img, p.title, {W / 2.0, 14}, 0.85, black, 0.5, 0, 2);
  int top = 14 + 30;
  if (!p.subtitle.empty()) {
    put(img, p.subtitle, {W / 2.0, top + 6.0}, 0.5, grey, 0.5, 0);
    top += 28;
  }
  // Rings: room for the orientation labels around them and the colour bar on the right.
  const double left = 100, right = 250, above = top + 40, below = 86;
  const double R = std::floor(std::min((W - left - right) / 2.0, (H - above - below) / 2.0));
  L.radius = R;
  L.cx = left + R;
  L.cy = above + R;
  const double cx = L.cx, cy = L.cy;

  // Segments.
  for (const Sector& s : sectors()) {
    const double v = p.values[static_cast<std::size_t>(s.segment - 1)];
    const bool data = std::isfinite(v);
    const Rgb fill = data ? bullseye_color(p.scale, fraction(v)) : kBullseyeNoDataColor;
    if (s.r0 == 0) {
      cv::circle(img, sub(cx, cy), cvRound(s.r1 * R * kSub), bgr(fill), cv::FILLED, cv::LINE_AA, kShift);
    } else {
      std::vector<cv::Point> poly;
      const int n = static_cast<int>(std::ceil((s.a1 - s.a0) * 2));  // every half degree
      for (int i = 0; i <= n; ++i) {
        const cv::Point2d q = polar(cx, cy, s.r1 * R, s.a0 + (s.a1 - s.a0) * i / n);
        poly.push_back(sub(q.x, q.y));
      }
      for (int i = n; i >= 0; --i) {
        const cv::Point2d q = polar(cx, cy, s.r0 * R, s.a0 + (s.a1 - s.a0) * i / n);
        poly.push_back(sub(q.x, q.y));
      }
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, bgr(fill), cv::LINE_AA, kShift);
    }
  }
  // Boundaries: ring circles and sector lines.
  for (double f : {0.25, 0.5, 0.75, 1.0})
    cv::circle(img, sub(cx, cy), cvRound(f * R * kSub), edge, 2, cv::LINE_AA, kShift);
  for (int k = 0; k < 6; ++k) {
    const double a = 60.0 * k;  // basal and mid boundaries at 0, 60, ..., 300 degrees
    const cv::Point2d q0 = polar(cx, cy, 0.5 * R, a), q1 = polar(cx, cy, R, a);
    cv::line(img, sub(q0.x, q0.y), sub(q1.x, q1.y), edge, 2, cv::LINE_AA, kShift);
  }
  for (int k = 0; k < 4; ++k) {
    const double a = 45.0 + 90.0 * k;
    const cv::Point2d q0 = polar(cx, cy, 0.25 * R, a), q1 = polar(cx, cy, 0.5 * R, a);
    cv::line(img, sub(q0.x, q0.y), sub(q1.x, q1.y), edge, 2, cv::LINE_AA, kShift);
  }
  // Numbers and values at the sector centres.
  const double vscale = std::clamp(R / 500.0, 0.45, 0.8), nscale = 0.85 * vscale;
  for (const Sector& s : sectors()) {
    const double v = p.values[static_cast<std::size_t>(s.segment - 1)];
    const bool data = std::isfinite(v);
    const Rgb fill = data ? bullseye_color(p.scale, fraction(v)) : kBullseyeNoDataColor;
    const cv::Scalar ink = luminance(fill) > 140 ? black : cv::Scalar(255, 255, 255);
    const cv::Point2d c = s.r0 == 0 ? cv::Point2d(cx, cy) : polar(cx, cy, 0.5 * (s.r0 + s.r1) * R, 0.5 * (s.a0 + s.a1));
    const double gap = 0.035 * R;
    put(img, std::to_string(s.segment), {c.x, c.y - gap}, nscale, ink, 0.5, 1.0);
    if (data)
      put(img, format_value(v, p.decimals), {c.x, c.y + gap}, vscale, ink, 0.5, 0.0, 2);
    else
      put(img, "no data", {c.x, c.y + gap}, 0.75 * nscale, ink, 0.5, 0.0);
  }
  // Orientation.
  const double oscale = 0.6;
  put(img, "anterior", {cx, cy - R - 12}, oscale, black, 0.5, 1.0);
  put(img, "inferior", {cx, cy + R + 12}, oscale, black, 0.5, 0.0);
  put(img, "septal", {cx - R - 10, cy}, oscale, black, 1.0, 0.5);
  put(img, "lateral", {cx + R + 10, cy}, oscale, black, 0.0, 0.5);
  put(img, "AHA 17 segments seen from the apex: basal 1-6 outside, mid 7-12, apical 13-16, apex 17 in the centre",
      {W / 2.0, H - 44.0}, 0.45, grey, 0.5, 1.0);
  put(img, "counter-clockwise 1 anterior, 2 anteroseptal, 3 inferoseptal, 4 inferior, 5 inferolateral, "
           "6 anterolateral",
      {W / 2.0, H - 20.0}, 0.45, grey, 0.5, 1.0);

  // Colour bar.
  L.bar_width = 28;
  L.bar_height = static_cast<int>(std::lround(1.5 * R));
  L.bar_x = static_cast<int>(std::lround(cx + R + 120));
  L.bar_y = static_cast<int>(std::lround(cy - 0.75 * R));
  for (int i = 0; i < L.bar_height; ++i) {
    const double u = 1.0 - (i + 0.5) / L.bar_height;
    cv::line(img, cv::Point(L.bar_x, L.bar_y + i), cv::Point(L.bar_x + L.bar_width - 1, L.bar_y + i),
             bgr(bullseye_color(p.scale, u)), 1, cv::LINE_8);
  }
  cv::rectangle(img, cv::Rect(L.bar_x - 1, L.bar_y - 1, L.bar_width + 2, L.bar_height + 2), black, 1, cv::LINE_8);
  const std::vector<double> ticks = nice_ticks(L.vmin, L.vmax, 6);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  const double eps = 1e-9 * (L.vmax - L.vmin);
  for (double t : ticks) {
    if (t < L.vmin - eps || t > L.vmax + eps) continue;
    const double y = L.bar_y + (1.0 - fraction(t)) * L.bar_height;
    cv::line(img, sub(L.bar_x + L.bar_width, y), sub(L.bar_x + L.bar_width + 6, y), black, 1, cv::LINE_AA, kShift);
    put(img, format_tick(t, step), {L.bar_x + L.bar_width + 10.0, y}, 0.5, black, 0.0, 0.5);
  }
  {
    int base = 0;
    const double w = cv::getTextSize(p.unit, kFont, 0.55, 1, &base).width;
    const double x = std::min(L.bar_x + L.bar_width / 2.0, W - 8 - w / 2);
    put(img, p.unit, {x, L.bar_y - 14.0}, 0.55, black, 0.5, 1.0);
  }
  const int ny = L.bar_y + L.bar_height + 22;
  cv::rectangle(img, cv::Rect(L.bar_x, ny, L.bar_width, 16), bgr(kBullseyeNoDataColor), cv::FILLED);
  cv::rectangle(img, cv::Rect(L.bar_x - 1, ny - 1, L.bar_width + 2, 18), black, 1);
  put(img, "no data", {L.bar_x + L.bar_width + 10.0, ny + 8.0}, 0.5, black, 0.0, 0.5);

  AtomicFile out(png);
  PROHEART_REQUIRE(cv::imwrite(out.temp_path().string(), img), png.string(), "output", "cannot write the PNG");
  out.commit();
  return L;
}

}  // namespace proheart
