#pragma once
// Thresholding of scalar images into binary masks (0/1).
//
// Instantiated for uint8, int16, uint16, int32, float and double images. NaN voxels are never
// in a mask and are ignored by Otsu's histogram.

#include <cstdint>

#include "image/image3.h"

namespace proheart {

/// Mask of the voxels with value >= t (same grid as `image`).
template <class T>
Mask3 threshold_value(const Image3<T>& image, double t);

/// Mask of the voxels with lo <= value <= hi. lo > hi (or NaN) is an InputError (field "range").
template <class T>
Mask3 threshold_range(const Image3<T>& image, double lo, double hi);

struct OtsuParams {
  /// Histogram bins over [min, max] of the finite voxel values. For an integer image whose
  /// range max - min + 1 is at most `bins`, one bin per integer value is used instead, so the
  /// threshold is an integer.
  int bins = 256;
};

struct OtsuResult {
  /// The mask is value >= threshold. It is the lower edge of the first bin of the upper class
  /// (for integer images with one bin per value: the smallest value of the upper class); when
  /// consecutive splits tie (empty bins between the classes), the middle of their edges.
  double threshold = 0;
  /// Otsu's criterion at the optimum: between-class variance / total variance, in [0, 1]
  /// (computed on the histogram).
  double separability = 0;
  Mask3 mask;
};

/// Otsu's threshold: the split of the histogram that maximises the between-class variance
/// w0 w1 (mu0 - mu1)^2 (class means from the voxel values, not the bin centres). Among
/// splits that tie without being consecutive, the lowest wins. An image with fewer than two distinct
/// finite values is an InputError (field "voxels"). `params.bins` >= 2.
template <class T>
OtsuResult threshold_otsu(const Image3<T>& image, const OtsuParams& params = {});

/// Number of nonzero voxels of a mask.
std::size_t count_nonzero(const Mask3& mask);

}  // namespace proheart
