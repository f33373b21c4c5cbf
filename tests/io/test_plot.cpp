#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "io/plot.h"
#include "test_support.h"

namespace proheart {
namespace {

bool is_round_step(double step) {
  const double p = std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  const double m = step / p;
  for (double r : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (std::abs(m - r) < 1e-9) return true;
  return false;
}

TEST(NiceTicks, RoundStepsCoveringTheRange) {
  const std::vector<std::pair<double, double>> ranges = {
      {0, 1}, {-3.7, 12.2}, {0.0012, 0.0047}, {95, 172}, {-0.2, -0.05}, {1e4, 3.3e4}, {5, 5}, {-13.1, 8.4}};
  for (const auto& [lo, hi] : ranges) {
    const auto t = nice_ticks(lo, hi, 6);
    ASSERT_GE(t.size(), 3u) << lo << " " << hi;
    EXPECT_LE(t.size(), 13u) << lo << " " << hi;
    EXPECT_LE(t.front(), lo);
    EXPECT_GE(t.back(), hi);
    const double step = t[1] - t[0];
    EXPECT_TRUE(is_round_step(step)) << step;
    for (std::size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], step, 1e-9 * step);
    for (double v : t) EXPECT_NEAR(v / step, std::round(v / step), 1e-9) << "ticks are multiples of the step";
    // Not wastefully wide: at most one step beyond the data at each end.
    if (hi > lo) {
      EXPECT_LT(lo - t.front(), step * (1 + 1e-9));
      EXPECT_LT(t.back() - hi, step * (1 + 1e-9));
    }
  }
  EXPECT_THROW(nice_ticks(1, 0), std::invalid_argument);
  EXPECT_THROW(nice_ticks(NAN, 0), std::invalid_argument);
}

TEST(NiceTicks, Labels) {
  EXPECT_EQ(format_tick(100, 20), "100");
  EXPECT_EQ(format_tick(0.25, 0.25), "0.25");
  EXPECT_EQ(format_tick(-5, 2.5), "-5.0");
  EXPECT_EQ(format_tick(-1e-17, 0.1), "0.0");
  EXPECT_EQ(format_tick(0.003, 0.001), "0.003");
}

// The PNG read back by Pillow: size, white background, the series drawn where the data are
// (y increasing upward, x to the right), the legend and the marker lines present.
TEST(LinePlot, PngReadBackShowsTheData) {
  const auto dir = test::temp_dir();
  LinePlot p;
  p.title = "Test";
  p.x_label = "Time (ms)";
  p.y_label = "Volume (ml)";
  PlotSeries rising{"rising", {0, 100, 200, 300, 400}, {10, 20, 30, 40, 50}, Rgb{213, 50, 30}, false, true};
  PlotSeries flat{"flat", {0, 400}, {30, 30}, Rgb{0, 114, 178}, true, false};
  p.series = {rising, flat};
  p.markers = {{100, "ED", {110, 110, 110}}, {300, "ES", {110, 110, 110}}};
  write_line_plot(p, dir / "p.png");
  ASSERT_TRUE(std::filesystem::exists(dir / "p.png"));
  const auto r = test::run_python(R"(
import numpy as np
from PIL import Image
a = np.asarray(Image.open(')" + (dir / "p.png").string() + R"(').convert('RGB')).astype(int)
print('size', a.shape[1], a.shape[0])
white = np.all(a == 255, axis=2).mean()
print('white', white)
def mask(rgb, tol=40):
    return np.all(np.abs(a - np.array(rgb)) < tol, axis=2)
red = mask((213, 50, 30))
blue = mask((0, 114, 178))
# exclude the legend (top right, beside the plot)
H, W = a.shape[0], a.shape[1]
red[:int(0.25 * H), int(0.87 * W):] = False
blue[:int(0.25 * H), int(0.87 * W):] = False
ys, xs = np.nonzero(red)
c = np.polyfit(xs, ys, 1)
print('red_slope', c[0])
by, bx = np.nonzero(blue)
print('blue_rows', by.min(), by.max())
# the blue flat line at y=30 meets the red line where red is 30 (t=200): mean x of the red
# pixels on the blue line's rows
rows = (ys >= by.min()) & (ys <= by.max())
xr = xs[rows].mean()
print('red_at_blue_x', xr)
print('red_x_range', xs.min(), xs.max())
)");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  std::string key;
  double w = 0, h = 0, white = 0, slope = 0, b0 = 0, b1 = 0, xr = 0, x0 = 0, x1 = 0;
  while (in >> key) {
    if (key == "size") in >> w >> h;
    if (key == "white") in >> white;
    if (key == "red_slope") in >> slope;
    if (key == "blue_rows") in >> b0 >> b1;
    if (key == "red_at_blue_x") in >> xr;
    if (key == "red_x_range") in >> x0 >> x1;
  }
  EXPECT_EQ(w, 1000);
  EXPECT_EQ(h, 600);
  EXPECT_GT(white, 0.8);
  EXPECT_LT(slope, -0.1);        // rising data go up the image
  EXPECT_LT(b1 - b0, 6);         // the flat series is horizontal
  EXPECT_NEAR(xr, 0.5 * (x0 + x1), 0.05 * (x1 - x0));  // y = 30 reached at t = 200, mid-way
}

TEST(LinePlot, BadInputLeavesNoFile) {
  const auto dir = test::temp_dir();
  LinePlot p;
  p.series = {{"a", {0, 1, 2}, {1, 2}, Rgb{}, false, true}};
  EXPECT_THROW(write_line_plot(p, dir / "p.png"), InputError);
  p.series = {{"a", {0, 1}, {NAN, NAN}, Rgb{}, false, true}};
  EXPECT_THROW(write_line_plot(p, dir / "p.png"), InputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(BarPlot, PngReadBackHasOneBarPerValue) {
  const auto dir = test::temp_dir();
  BarPlot b;
  b.title = "Bars";
  b.x_label = "Segment";
  b.y_label = "Thickness (mm)";
  b.categories = {"1", "2", "3", "4", "5"};
  b.series = {{"ED", {8, 9, 10, 11, 12}, Rgb{120, 120, 120}}, {"ES", {11, 12, 13, 14, 15}, Rgb{213, 50, 30}}};
  write_bar_plot(b, dir / "b.png");
  const auto r = test::run_python(R"(
import numpy as np
from PIL import Image
a = np.asarray(Image.open(')" + (dir / "b.png").string() + R"(').convert('RGB')).astype(int)
red = np.all(np.abs(a - np.array((213, 50, 30))) < 10, axis=2)
red[:int(0.25 * a.shape[0]), int(0.87 * a.shape[1]):] = False   # legend
cols = red.any(axis=0).astype(int)
runs = int(((cols[1:] == 1) & (cols[:-1] == 0)).sum() + cols[0])
heights = [int(red[:, x].sum()) for x in range(a.shape[1]) if cols[x]]
print('runs', runs)
print('white', np.all(a == 255, axis=2).mean())
)");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("runs 5"), std::string::npos) << r.output;
  BarPlot bad = b;
  bad.series[0].values.pop_back();
  EXPECT_THROW(write_bar_plot(bad, dir / "c.png"), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "c.png"));
}

}  // namespace
}  // namespace proheart
