#pragma once
// Exact Euclidean distance transforms of binary masks, in mm, in linear time.
//
// The algorithm is the separable lower envelope of parabolas of Felzenszwalb & Huttenlocher
// (2012, "Distance transforms of sampled functions"; the same construction as Meijster et al.
// 2000): a 1D pass along x finds the nearest feature in each row, then one lower-envelope pass
// along y and one along z. Each pass is O(n) per line, so the whole transform is O(voxels) and
// independent of the distances involved (and of any morphology radius built on it).
//
// Metric. Distances are between voxel centres, with the voxel size along index axis a taken as
// w_a = the norm of column a of the affine (ImageGeometry::spacing()). For an oblique affine this
// assumes the index axes are orthogonal in world space (true for every rotation + spacing affine,
// i.e. every NIfTI qform); for a sheared affine the result is the distance in the metric
// diag(w_x^2, w_y^2, w_z^2), not the true world distance.
//
// Squared distances are computed in double, in the fixed order
//   d^2 = (w_x^2 * dx^2 + w_y^2 * dy^2) + w_z^2 * dz^2      (dx, dy, dz integer voxel offsets),
// so they equal a brute-force minimum written the same way bit for bit (up to ties between
// different offsets whose rounded sums differ by one ulp).

#include <limits>

#include "image/image3.h"

namespace proheart {

/// Options of the distance transforms.
struct DistanceParams {
  /// When true, every voxel outside the grid counts as foreground (a feature at distance
  /// w_a * (i_a + 1) or w_a * (n_a - i_a) along each axis); when false (default) the outside
  /// does not exist for the transform.
  bool outside_is_foreground = false;
};

/// Squared Euclidean distance (mm^2) from each voxel centre to the centre of the nearest
/// foreground voxel (mask != 0). Foreground voxels get 0. If there is no foreground (and the
/// outside is not foreground), every voxel gets +infinity.
/// `mask`: any dims (empty allowed), spacing from its affine (see the header note).
/// Returns an image on the same grid.
Image3<double> squared_distance_transform(const Mask3& mask, const DistanceParams& params = {});

/// Euclidean distance (mm) to the nearest foreground voxel: the square root of
/// squared_distance_transform. +infinity where there is no foreground.
Image3<double> distance_transform(const Mask3& mask, const DistanceParams& params = {});

/// Signed distance (mm) between voxel centres: for a background voxel, +distance to the nearest
/// foreground voxel; for a foreground voxel, -distance to the nearest background voxel (so it is
/// <= -min spacing inside and >= +min spacing outside; it is never 0). The outside of the grid
/// counts as background when `params.outside_is_foreground` is false (the default), i.e. a mask
/// that touches the border has its border voxels at -w from the boundary.
/// Where the mask is all foreground (and the outside is not background) the value is -infinity;
/// all background gives +infinity.
Image3<double> signed_distance_transform(const Mask3& mask, const DistanceParams& params = {});

/// Which voxels lie within a distance of a feature set: the building block of the morphology.
struct WithinDistanceParams {
  /// Feature voxels are those with mask != 0 (false) or those with mask == 0 (true).
  bool features_are_zero_voxels = false;
  /// Voxels outside the grid count as features.
  bool outside_is_feature = false;
  /// Value written where the squared distance to the nearest feature is <= radius^2, and the
  /// value written elsewhere.
  std::uint8_t within_value = 1;
  std::uint8_t beyond_value = 0;
};

/// Mask that is `within_value` at voxels whose distance (mm, voxel centre to feature voxel
/// centre, metric of the header note) to the nearest feature is <= radius_mm, `beyond_value`
/// elsewhere. The comparison is d^2 <= radius_mm * radius_mm exactly, with d^2 computed in the
/// order stated in the header note. The cost is bounded by that of the full transform whatever
/// the radius: along y and z, a radius of at most 6 voxels uses the exact minimum over the
/// window of offsets (vectorised, cheaper there), larger radii the lower envelope; no
/// volume-sized scratch is needed in the first case. `radius_mm` >= 0, finite, else InputError
/// (field "radius").
Mask3 within_distance(const Mask3& mask, double radius_mm, const WithinDistanceParams& params = {});

}  // namespace proheart
