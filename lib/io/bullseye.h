#pragma once
// AHA 17-segment bull's-eye (polar) plots (Cerqueira et al., Circulation 2002), drawn with OpenCV
// (anti-aliased) and written as PNG.
//
// Layout, as the AHA draws it: the LV seen from the apex, unrolled into four concentric rings of
// equal width R/4 (R = the outer radius): basal segments 1-6 outside, mid 7-12, apical 13-16, the
// apex (17) the central disc. Anterior at the top, septum on the left, inferior at the bottom,
// lateral on the right; counter-clockwise on the figure, as seen from the apex (the order of
// lib/anatomy/aha.h):
//   basal / mid ring, 60-degree sectors centred at (angle counter-clockwise from the 3 o'clock
//   direction): 1/7 anterior 90, 2/8 anteroseptal 150, 3/9 inferoseptal 210, 4/10 inferior 270,
//   5/11 inferolateral 330, 6/12 anterolateral 30;
//   apical ring, 90-degree sectors: 13 anterior 90, 14 septal 180, 15 inferior 270, 16 lateral 0.
// Each segment shows its number and its value; a segment without a value (NaN) is grey
// (kNoDataColor) and reads "no data". A colour bar at the right gives the colour scale with
// its unit and range; the title and the orientation are written on the figure.

#include <array>
#include <filesystem>
#include <limits>
#include <string>

#include "io/plot.h"

namespace proheart {

enum class BullseyeScale {
  diverging,   ///< signed values: blue (negative) - white (0) - red (positive); range symmetric about 0
  sequential,  ///< e.g. times: dark purple (low) - blue - green - yellow (high)
};

/// The fill of a segment without data.
inline constexpr Rgb kBullseyeNoDataColor{160, 160, 160};

struct BullseyePlot {
  std::string title;                         ///< first line, e.g. "Peak circumferential strain"
  std::string subtitle;                      ///< second line (definition), may be empty
  std::string unit;                          ///< colour bar label, e.g. "strain (%)"
  std::array<double, 17> values;             ///< segment s at [s - 1]; NaN = no data
  BullseyeScale scale = BullseyeScale::diverging;
  /// Colour range. NaN (default): automatic, at round numbers covering the values: symmetric
  /// about 0 for the diverging scale, [min, max] for the sequential one. Values outside it get
  /// the end colours.
  double vmin = std::numeric_limits<double>::quiet_NaN();
  double vmax = std::numeric_limits<double>::quiet_NaN();
  int decimals = 1;                          ///< of the values written in the segments
  int width = 960, height = 820;             ///< pixels
};

/// Where things were drawn (pixels, x right, y down, origin at the top-left pixel's centre).
struct BullseyeLayout {
  double cx = 0, cy = 0;   ///< centre of the rings
  double radius = 0;       ///< outer radius R of the basal ring; ring boundaries at R/4, R/2, 3R/4
  int bar_x = 0, bar_y = 0, bar_width = 0, bar_height = 0;  ///< colour bar: row bar_y + i has
  /// the value vmax - (i + 0.5) / bar_height (vmax - vmin), i = 0..bar_height-1
  double vmin = 0, vmax = 0;  ///< the colour range used
};

/// Colour of a position u in [0, 1] along a scale (clamped).
Rgb bullseye_color(BullseyeScale scale, double u);

/// Draws the plot and writes it as PNG (AtomicFile). Throws InputError (field "bullseye") for a
/// size too small to draw, a range with vmin >= vmax or only one end given.
BullseyeLayout write_bullseye(const BullseyePlot& plot, const std::filesystem::path& png);

}  // namespace proheart
