#pragma once
// Internal to lib/io's OpenCV drawings (plot.cpp, bullseye.cpp, contour_overlay.cpp): the font
// and colour conversion they share. Include only from lib/io's .cpp files, after OpenCV (whose
// headers are private to lib/io). Not a public API.

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "io/plot.h"

namespace proheart::detail {

inline constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

/// An RGB colour as OpenCV's BGR scalar.
inline cv::Scalar bgr(const Rgb& c) { return {double(c.b), double(c.g), double(c.r)}; }

}  // namespace proheart::detail
