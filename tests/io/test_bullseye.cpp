// The AHA bull's-eye renderer, read back by an independent reader: matplotlib (Debian's
// /usr/bin/python3) reads the PNG, the test places each segment from the AHA 2002 layout itself
// (Cerqueira et al.: basal 1-6 outer ring, mid 7-12, apical 13-16, apex 17 in the centre;
// 1 anterior at the top, then counter-clockwise anteroseptal, inferoseptal, inferior,
// inferolateral, anterolateral; apical 13 anterior top, 14 septal left, 15 inferior bottom,
// 16 lateral right), takes the dominant colour around the segment's centre and maps it back
// through the colour bar drawn in the same PNG. Every segment has its own value, so a rotated
// or mirrored layout, or a wrong ring, fails.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "core/error.h"
#include "io/bullseye.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

struct ReadBack {
  std::map<int, double> value;            // segment -> value read through the colour bar
  std::map<int, std::array<int, 3>> rgb;  // segment -> dominant colour
  std::map<int, double> bar_distance;     // segment -> RGB distance to the nearest bar colour
  std::string output;
  int status = -1;
};

// The reader: independent of OpenCV and of the renderer's code (only the layout's scale, the
// ring centre and radius and the bar's rectangle, come from the renderer).
ReadBack read_back(const fs::path& png, const BullseyeLayout& L) {
  std::ostringstream py;
  py.precision(17);
  py << R"(
import math
import numpy as np
import matplotlib
matplotlib.use('Agg')
import matplotlib.image as mpimg
img = mpimg.imread(')" << png.string() << R"(')
img = np.round(img[:, :, :3] * 255).astype(int)
cx, cy, R = )" << L.cx << ", " << L.cy << ", " << L.radius << R"(
bx, by, bw, bh = )" << L.bar_x << ", " << L.bar_y << ", " << L.bar_width << ", " << L.bar_height << R"(
vmin, vmax = )" << L.vmin << ", " << L.vmax << R"(
# AHA 2002 layout: (segment, inner radius / R, outer radius / R, centre angle deg CCW from 3 o'clock)
segs = []
for k in range(6):
    segs.append((1 + k, 0.75, 1.0, 90 + 60 * k))
    segs.append((7 + k, 0.5, 0.75, 90 + 60 * k))
for k in range(4):
    segs.append((13 + k, 0.25, 0.5, 90 + 90 * k))
segs.append((17, 0.0, 0.25, 0))
# Colour bar: its central column, rows i -> value vmax - (i + 0.5) / bh (vmax - vmin).
col = img[by:by + bh, bx + bw // 2, :]
vals = vmax - (np.arange(bh) + 0.5) / bh * (vmax - vmin)
for s, r0, r1, a in segs:
    rc = 0.0 if r0 == 0 else 0.5 * (r0 + r1) * R
    x0 = cx + rc * math.cos(math.radians(a))
    y0 = cy - rc * math.sin(math.radians(a))
    rad = 0.3 * 0.25 * R
    ys, xs = np.mgrid[int(y0 - rad):int(y0 + rad) + 1, int(x0 - rad):int(x0 + rad) + 1]
    m = (xs - x0) ** 2 + (ys - y0) ** 2 <= rad * rad
    px = img[ys[m], xs[m], :]
    keys, counts = np.unique(px, axis=0, return_counts=True)
    c = keys[np.argmax(counts)]
    d = np.sqrt(((col - c) ** 2).sum(axis=1))
    i = int(np.argmin(d))
    print('seg', s, vals[i], c[0], c[1], c[2], d[i], counts.max() / m.sum())
# Layout check: just outside the rings is background, just inside is segment 1's colour.
out = img[int(round(cy - 1.04 * R)), int(round(cx + 0.2 * R)), :]
print('outside', out[0], out[1], out[2])
ins = img[int(round(cy - 0.97 * R)), int(round(cx + 0.1 * R)), :]
print('inside', ins[0], ins[1], ins[2])
)";
  ReadBack rb;
  const auto r = test::run_python(py.str());
  rb.status = r.status;
  rb.output = r.output;
  std::istringstream in(r.output);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string k;
    l >> k;
    if (k == "seg") {
      int s;
      double v, d, frac;
      std::array<int, 3> c;
      l >> s >> v >> c[0] >> c[1] >> c[2] >> d >> frac;
      rb.value[s] = v;
      rb.rgb[s] = c;
      rb.bar_distance[s] = d;
    } else if (k == "outside" || k == "inside") {
      std::array<int, 3> c;
      l >> c[0] >> c[1] >> c[2];
      rb.rgb[k == "outside" ? -1 : -2] = c;
    }
  }
  return rb;
}

void expect_pattern(const BullseyePlot& p, const BullseyeLayout& L, const ReadBack& rb) {
  ASSERT_EQ(rb.status, 0) << rb.output;
  ASSERT_EQ(rb.value.size(), 17u) << rb.output;
  // Tolerance: 1% of the colour range (5 rows of a ~460-row bar): the colours are 8-bit and the
  // bar is sampled row by row; neighbouring segments differ by several times this.
  const double tol = 0.01 * (L.vmax - L.vmin);
  double worst = 0;
  for (int s = 1; s <= 17; ++s) {
    const double v = p.values[static_cast<std::size_t>(s - 1)];
    SCOPED_TRACE("segment " + std::to_string(s));
    if (std::isfinite(v)) {
      EXPECT_NEAR(rb.value.at(s), v, tol) << rb.output;
      worst = std::max(worst, std::abs(rb.value.at(s) - v));
      EXPECT_LT(rb.bar_distance.at(s), 6.0) << "the segment's colour is on the bar";
    } else {
      const auto c = rb.rgb.at(s);
      EXPECT_NEAR(c[0], kBullseyeNoDataColor.r, 2);
      EXPECT_NEAR(c[1], kBullseyeNoDataColor.g, 2);
      EXPECT_NEAR(c[2], kBullseyeNoDataColor.b, 2);
      EXPECT_GT(rb.bar_distance.at(s), 30.0) << "no data is not a colour of the bar";
    }
  }
  std::printf("bull's-eye read back: largest |value - given| %.3f, tolerance %.3f (range %g..%g)\n", worst, tol,
              L.vmin, L.vmax);
  EXPECT_EQ(rb.rgb.at(-1), (std::array<int, 3>{255, 255, 255})) << "background just outside the basal ring";
  EXPECT_EQ(rb.rgb.at(-2), rb.rgb.at(1)) << "segment 1 fills the ring up to R";
}

TEST(Bullseye, DivergingPatternReadsBackSegmentBySegment) {
  const fs::path dir = test::temp_dir();
  BullseyePlot p;
  p.title = "Known pattern (diverging)";
  p.subtitle = "value = -24 + 2.9 (s - 1), segment 5 without data";
  p.unit = "strain (%)";
  for (int s = 1; s <= 17; ++s) p.values[static_cast<std::size_t>(s - 1)] = -24 + 2.9 * (s - 1);
  p.values[4] = std::numeric_limits<double>::quiet_NaN();
  const BullseyeLayout L = write_bullseye(p, dir / "bullseye.png");
  // Automatic range: round numbers, symmetric about 0, covering every value.
  EXPECT_DOUBLE_EQ(L.vmin, -L.vmax);
  EXPECT_GE(L.vmax, 24.0);
  EXPECT_LE(L.vmax, 30.0);
  expect_pattern(p, L, read_back(dir / "bullseye.png", L));
}

TEST(Bullseye, SequentialPatternWithAGivenRange) {
  const fs::path dir = test::temp_dir();
  BullseyePlot p;
  p.title = "Known pattern (sequential)";
  p.unit = "time to peak (ms)";
  p.scale = BullseyeScale::sequential;
  p.decimals = 0;
  p.vmin = 250, p.vmax = 450;
  // Not monotone in the segment number: a reversed order would fail too.
  const double v[17] = {300, 420, 260, 390, 330, 275, 360, 440, 310, 285, 405, 345, 265, 430, 320, 380, 350};
  for (int s = 0; s < 17; ++s) p.values[static_cast<std::size_t>(s)] = v[s];
  p.values[16] = std::numeric_limits<double>::quiet_NaN();  // the apex without data
  const BullseyeLayout L = write_bullseye(p, dir / "bullseye.png");
  EXPECT_DOUBLE_EQ(L.vmin, 250);
  EXPECT_DOUBLE_EQ(L.vmax, 450);
  expect_pattern(p, L, read_back(dir / "bullseye.png", L));
}

TEST(Bullseye, ColourScalesAreOrderedAndBadRangesAreInputErrors) {
  // Diverging: white in the middle, blue below, red above; sequential: darker to lighter.
  const Rgb mid = bullseye_color(BullseyeScale::diverging, 0.5);
  EXPECT_GT(mid.r + mid.g + mid.b, 3 * 240);
  const Rgb lo = bullseye_color(BullseyeScale::diverging, 0.0), hi = bullseye_color(BullseyeScale::diverging, 1.0);
  EXPECT_GT(lo.b, lo.r);
  EXPECT_GT(hi.r, hi.b);
  double prev = -1;
  for (int i = 0; i <= 20; ++i) {
    const Rgb c = bullseye_color(BullseyeScale::sequential, i / 20.0);
    const double lum = 0.299 * c.r + 0.587 * c.g + 0.114 * c.b;
    EXPECT_GT(lum, prev) << "sequential scale lightness increases, at " << i / 20.0;
    prev = lum;
  }
  const fs::path dir = test::temp_dir();
  BullseyePlot p;
  p.values.fill(1.0);
  p.vmin = 2, p.vmax = 1;
  auto e = test::input_error([&] { write_bullseye(p, dir / "a.png"); }, "vmin > vmax");
  EXPECT_EQ(e.field(), "bullseye");
  p.vmax = std::numeric_limits<double>::quiet_NaN();
  e = test::input_error([&] { write_bullseye(p, dir / "b.png"); }, "one end only");
  EXPECT_EQ(e.field(), "bullseye");
  EXPECT_FALSE(fs::exists(dir / "a.png"));
  EXPECT_FALSE(fs::exists(dir / "b.png"));
}

}  // namespace
}  // namespace proheart
