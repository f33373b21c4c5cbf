// Contour overlays on an image slice (io/contour_overlay.h), read back with matplotlib: the drawn
// contour lies where its pixel coordinates say, in the slice as the scanner stores it (column to
// the right, row down), after the crop and the enlargement.

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "io/contour_overlay.h"
#include "test_support.h"

namespace proheart {

TEST(ContourOverlay, AContourIsDrawnWhereItsPixelCoordinatesSay) {
  const std::filesystem::path d = test::temp_dir();
  SliceOverlay o;
  o.columns = 64;
  o.rows = 48;
  o.scale = 3;
  o.crop_margin_px = 0;  // the whole slice
  // A horizontal ramp, so the image's extent is found in the PNG by its grey pixels (its first
  // column is the darkest: black).
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.columns; ++c) o.pixels.push_back(static_cast<float>(20 + c));
  // A circle of radius 8 about (column 40, row 15): off-centre, so a flip or a transpose shows.
  OverlayContour circle;
  circle.label = "circle";
  for (int k = 0; k < 180; ++k)
    circle.points.emplace_back(40 + 8 * std::cos(k * M_PI / 90), 15 + 8 * std::sin(k * M_PI / 90));
  circle.color = {0, 114, 178};
  o.contours.push_back(circle);
  write_slice_overlay(o, d / "o.png");
  const auto py = test::run_python("import matplotlib.image as mi, numpy as np\n"
                                   "im = (mi.imread('" + (d / "o.png").string() + "')[..., :3] * 255).round()\n" + R"(
grey = (im[..., 0] == im[..., 1]) & (im[..., 1] == im[..., 2]) & (im[..., 0] < 250)
rows = np.nonzero(grey.mean(axis=1) > 0.5)[0]
cols = np.nonzero(grey[rows].mean(axis=0) > 0.5)[0]
top, left = rows.min(), cols.min()
m = np.all(np.abs(im - np.array([0, 114, 178])) < 30, axis=2)
m[:top] = False
m[rows.max() + 1:] = False  # the legend's sample line
ys, xs = np.nonzero(m)
# back to slice pixel coordinates: block (c, r) spans [c s, (c + 1) s) and its centre is (c + 0.5) s
x = (xs - left + 0.5) / 3 - 0.5
y = (ys - top + 0.5) / 3 - 0.5
cx, cy = x.mean(), y.mean()
r = np.hypot(x - cx, y - cy)
print(rows.max() - top + 1, cx, cy, r.mean())
)");
  ASSERT_EQ(py.status, 0) << py.output;
  std::istringstream in(py.output);
  double h = 0, cx = 0, cy = 0, r = 0;
  in >> h >> cx >> cy >> r;
  std::printf("slice drawn %g px high; circle centre (%.2f, %.2f), radius %.2f (slice pixels)\n", h, cx, cy, r);
  EXPECT_EQ(h, 48 * 3);
  // The line is 2 px wide on a 3x enlargement: a third of a slice pixel.
  EXPECT_NEAR(cx, 40, 0.35);
  EXPECT_NEAR(cy, 15, 0.35);
  EXPECT_NEAR(r, 8, 0.35);
}

TEST(ContourOverlay, PixelsThatAreNotTheSlicesSizeAreRefused) {
  SliceOverlay o;
  o.columns = 4;
  o.rows = 4;
  o.pixels.assign(15, 0.0f);
  EXPECT_THROW(write_slice_overlay(o, test::temp_dir() / "o.png"), InputError);
}

}  // namespace proheart
