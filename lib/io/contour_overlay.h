#pragma once
// Contours drawn over an image slice (PNG, OpenCV): the views to check a segmentation by eye.
// A short-axis slice is shown as the scanner stores it (column to the right, row down), grey
// levels windowed between two percentiles, cropped around the contours and enlarged; each
// contour is a polyline in pixel coordinates (x = column, y = row, pixel centres at integers),
// anti-aliased, in its colour, with a legend.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/plot.h"

namespace proheart {

struct OverlayContour {
  std::string label;                      ///< legend entry
  std::vector<Eigen::Vector2d> points;    ///< pixel coordinates (column, row)
  bool closed = true;                     ///< a closed polygon (expert) or open segments
  /// Open contours: consecutive pairs (0-1, 2-3, ...) are separate segments (a plane section).
  bool segments = false;
  Rgb color{230, 159, 0};
};

struct SliceOverlay {
  std::string title;
  int columns = 0, rows = 0;
  std::vector<float> pixels;              ///< row-major, column fastest: pixels[row * columns + column]
  std::vector<OverlayContour> contours;
  double crop_margin_px = 25;             ///< around the contours' bounding box (0: the whole slice)
  int scale = 4;                          ///< enlargement of the cropped slice
};

/// Draws the slice and its contours and writes a PNG (atomic). InputError (field "output") if
/// the file cannot be written; (field "pixels") if the pixel count is not columns x rows.
void write_slice_overlay(const SliceOverlay& overlay, const std::filesystem::path& png);

/// Several overlays side by side in one PNG (e.g. ED and ES of one slice), each at its own crop.
void write_slice_overlays(const std::vector<SliceOverlay>& overlays, const std::filesystem::path& png);

}  // namespace proheart
