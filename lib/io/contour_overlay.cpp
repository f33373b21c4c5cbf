#include "io/contour_overlay.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/cv_drawing.h"

namespace proheart {
namespace {

using detail::kFont;

using detail::bgr;

// The slice, windowed (1st-99th percentile), cropped and enlarged, with its contours.
cv::Mat render(const SliceOverlay& o) {
  const std::size_t n = static_cast<std::size_t>(o.columns) * static_cast<std::size_t>(o.rows);
  PROHEART_REQUIRE(o.columns > 0 && o.rows > 0 && o.pixels.size() == n, "", "pixels",
                   o.pixels.size() << " pixels for a " << o.columns << " x " << o.rows << " slice");
  PROHEART_REQUIRE(o.scale >= 1 && o.scale <= 16, "", "scale", "must be in [1, 16], got " << o.scale);
  std::vector<float> sorted(o.pixels);
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted[n / 100], hi = std::max(static_cast<double>(sorted[n - 1 - n / 100]), lo + 1e-6);
  // Crop: the contours' bounding box plus the margin, within the slice.
  double x0 = 0, y0 = 0, x1 = o.columns - 1, y1 = o.rows - 1;
  if (o.crop_margin_px > 0) {
    double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
    for (const auto& c : o.contours)
      for (const auto& p : c.points) {
        bx0 = std::min(bx0, p.x()), by0 = std::min(by0, p.y());
        bx1 = std::max(bx1, p.x()), by1 = std::max(by1, p.y());
      }
    if (bx1 >= bx0) {
      x0 = std::max(0.0, std::floor(bx0 - o.crop_margin_px)), y0 = std::max(0.0, std::floor(by0 - o.crop_margin_px));
      x1 = std::min(o.columns - 1.0, std::ceil(bx1 + o.crop_margin_px));
      y1 = std::min(o.rows - 1.0, std::ceil(by1 + o.crop_margin_px));
    }
  }
  const int cx0 = static_cast<int>(x0), cy0 = static_cast<int>(y0);
  const int w = static_cast<int>(x1) - cx0 + 1, h = static_cast<int>(y1) - cy0 + 1;
  cv::Mat grey(h, w, CV_8UC1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const double v = o.pixels[static_cast<std::size_t>(r + cy0) * static_cast<std::size_t>(o.columns) +
                                static_cast<std::size_t>(c + cx0)];
      grey.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(std::clamp(255.0 * (v - lo) / (hi - lo), 0.0, 255.0));
    }
  cv::Mat big;
  cv::resize(grey, big, cv::Size(w * o.scale, h * o.scale), 0, 0, cv::INTER_NEAREST);
  const int title_h = 34, legend_h = 22 * static_cast<int>(o.contours.size()) + 8;
  cv::Mat img(big.rows + title_h + legend_h, big.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat view = img(cv::Rect(0, title_h, big.cols, big.rows));
  cv::cvtColor(big, view, cv::COLOR_GRAY2BGR);
  // Pixel centre (c, r) -> the centre of its enlarged block; 8 sub-pixel bits for anti-aliasing.
  constexpr int kShift = 3;
  auto to_px = [&](const Eigen::Vector2d& p) {
    const double x = (p.x() - cx0 + 0.5) * o.scale, y = (p.y() - cy0 + 0.5) * o.scale + title_h;
    return cv::Point(static_cast<int>(std::lround(x * (1 << kShift))), static_cast<int>(std::lround(y * (1 << kShift))));
  };
  for (const auto& c : o.contours) {
    if (c.points.size() < 2) continue;
    if (c.segments) {
      for (std::size_t i = 0; i + 1 < c.points.size(); i += 2)
        cv::line(img, to_px(c.points[i]), to_px(c.points[i + 1]), bgr(c.color), 2, cv::LINE_AA, kShift);
    } else {
      std::vector<cv::Point> poly;
      for (const auto& p : c.points) poly.push_back(to_px(p));
      cv::polylines(img, poly, c.closed, bgr(c.color), 2, cv::LINE_AA, kShift);
    }
  }
  cv::putText(img, o.title, cv::Point(8, 24), kFont, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  int y = title_h + big.rows + 18;
  for (const auto& c : o.contours) {
    cv::line(img, cv::Point(10, y - 5), cv::Point(40, y - 5), bgr(c.color), 3, cv::LINE_AA);
    cv::putText(img, c.label, cv::Point(48, y), kFont, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    y += 22;
  }
  return img;
}

void write_png(const cv::Mat& img, const std::filesystem::path& png) {
  AtomicFile out(png);
  PROHEART_REQUIRE(cv::imwrite(out.temp_path().string(), img), png.string(), "output", "cannot write the PNG");
  out.commit();
}

}  // namespace

void write_slice_overlay(const SliceOverlay& overlay, const std::filesystem::path& png) {
  write_png(render(overlay), png);
}

void write_slice_overlays(const std::vector<SliceOverlay>& overlays, const std::filesystem::path& png) {
  PROHEART_REQUIRE(!overlays.empty(), png.string(), "output", "no slice to draw");
  std::vector<cv::Mat> parts;
  int h = 0, w = 0;
  for (const auto& o : overlays) {
    parts.push_back(render(o));
    h = std::max(h, parts.back().rows);
    w += parts.back().cols + (parts.size() > 1 ? 10 : 0);
  }
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  int x = 0;
  for (const auto& p : parts) {
    p.copyTo(img(cv::Rect(x, 0, p.cols, p.rows)));
    x += p.cols + 10;
  }
  write_png(img, png);
}

}  // namespace proheart
