#pragma once
// Resampling to a new voxel size, and cropping to a mask's bounding box.
//
// Instantiated for uint8, int16, uint16, int32, float and double images.

#include "image/image3.h"

namespace proheart {

enum class Interpolation {
  nearest,  ///< the value of the nearest voxel centre: for labels and masks
  linear    ///< trilinear; integer types are rounded to the nearest value
};

/// The grid with voxel size `spacing_mm` (> 0 on each index axis) that covers the same world
/// extent as `geometry` with the same orientation. Along index axis a the new size is
/// n'_a = max(1, round(n_a w_a / w'_a)); the first voxel's outer face stays where it was, so the
/// new voxel centres sit at old index -1/2 + (1/2 + i') w'_a / w_a. The affine's columns are
/// scaled by w'_a / w_a and its origin moved accordingly. Invalid spacing: InputError (field
/// "spacing").
ImageGeometry resampled_geometry(const ImageGeometry& geometry, const Vec3& spacing_mm);

/// Resamples `image` onto resampled_geometry(image.geometry(), spacing_mm). Samples that fall
/// beyond the outer voxel centres take the values at the border (clamped index), so a linear
/// function is reproduced exactly between the old outer centres.
template <class T>
Image3<T> resample_to_spacing(const Image3<T>& image, const Vec3& spacing_mm,
                              Interpolation interpolation);

/// A box of voxel indices: lo inclusive, hi exclusive, per axis.
struct IndexBox {
  Vec3i lo = Vec3i::Zero();
  Vec3i hi = Vec3i::Zero();
  bool empty() const { return (hi.array() <= lo.array()).any(); }
  Vec3i size() const { return (hi - lo).cwiseMax(0); }
};

/// The smallest box holding every nonzero voxel of `mask`; an empty box if there is none.
IndexBox mask_bounding_box(const Mask3& mask);

/// `box` grown by `margin_mm` (>= 0) on each side, ceil(margin_mm / w_a) voxels along axis a,
/// and clipped to the grid.
IndexBox grow_box(const IndexBox& box, const ImageGeometry& geometry, double margin_mm);

/// The sub-image inside `box` (clipped to the grid; must not be empty, else InputError field
/// "box"). The affine's origin becomes the world position of voxel `lo`, so every voxel keeps
/// its world position.
template <class T>
Image3<T> crop(const Image3<T>& image, const IndexBox& box);

/// Crops `image` to the bounding box of the nonzero voxels of `mask` (same grid as `image`,
/// else InputError field "mask") grown by `margin_mm`. An empty mask is an InputError (field
/// "mask").
template <class T>
Image3<T> crop_to_mask(const Image3<T>& image, const Mask3& mask, double margin_mm);

}  // namespace proheart
