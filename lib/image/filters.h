#pragma once
// Gaussian smoothing with sigma in mm, and image gradients in world units.
//
// Both are instantiated for float and double images.

#include "image/image3.h"

namespace proheart {

struct GaussianParams {
  /// Standard deviation (mm), the same in every world direction; >= 0. Along index axis a the
  /// kernel has sigma_mm / w_a voxels (w = ImageGeometry::spacing()).
  double sigma_mm = 1.0;
  /// The kernel is cut at radius ceil(truncate_sigmas * sigma_a) voxels (and renormalised to
  /// sum 1). At 4 sigma the lost tail makes the variance about 0.1% smaller than sigma^2.
  double truncate_sigmas = 4.0;
};

/// Separable Gaussian smoothing: three 1D passes (x, y, z) with sampled, normalised kernels.
/// The border is clamped (the image is extended by its edge values), so a constant image is
/// unchanged. NaN voxels spread NaN. sigma_mm = 0 returns a copy. Bad parameters (negative or
/// non-finite sigma, truncate < 1) are an InputError (field "sigma" / "truncate").
template <class T>
Image3<T> gaussian_smooth(const Image3<T>& image, const GaussianParams& params);

/// The gradient of an image in world coordinates: three images on the input's grid holding
/// dI/dx, dI/dy, dI/dz (intensity per mm) of the NIfTI world frame.
template <class T>
struct Gradient3 {
  Image3<T> x, y, z;
};

/// Gradient by central differences in index space, (I[i+1] - I[i-1]) / 2, one-sided at the
/// border (I[1] - I[0], I[n-1] - I[n-2]), 0 along an axis of size 1; then mapped to world
/// coordinates by the inverse transpose of the affine's linear part A:
///   grad_world = A^-T grad_index,
/// which for A = R diag(w) (a rotation and spacings) is R (grad_index / w). This is exact for
/// an image that is linear in world coordinates, oblique or sheared affines included.
template <class T>
Gradient3<T> gradient(const Image3<T>& image);

}  // namespace proheart
