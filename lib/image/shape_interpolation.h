#pragma once
// Shape-based interpolation of label images made of thick slices (cine MRI: 8-10 mm between
// slices, ~1.3 mm pixels) onto a grid of near-isotropic voxels.
//
// Method (Raya & Udupa 1990; Herman, Zheng & Bucholtz 1992): a region gets, in every input
// slice, its 2D signed distance (mm, negative inside, its zero level halfway between the pixel
// centres inside and outside); between two slices the distance is interpolated linearly along
// the slice axis, and the interpolated region is where it is negative.
//
// Several labels: nested unions, not one distance per label. The labels are ordered from the
// most enclosed in-plane (a cavity, whose boundary meets no background) to the least (the wall):
// l_1, ..., l_n, and the unions U_k = l_1 + ... + l_k (U_n: the whole heart) are interpolated,
// each through its own signed distance; a fine voxel takes l_k for the first k whose
// interpolated U_k holds it, background outside U_n. For nested regions A within B the signed
// distances satisfy d_A >= d_B in every slice and a linear interpolation keeps the order, so
// U_1 within U_2 within ... within U_n holds between slices too: a cavity never leaks out of its
// wall, and there is no gap between labels (every voxel of U_n gets one). One distance per label
// with the smallest winning (the textbook multi-label rule) fails on walls: a thin ring that
// moves by more than its thickness from one slice to the next has a positive interpolated
// distance everywhere in between, and the cavity then reaches the background (measured on the
// Sunnybrook ED label: 2,441 cavity voxels touching the background, against 0 here away from
// the open base).
//
// Caps (the ends of each label along the slice axis). A thick slice stands for its slab: the
// expert's slice-summation volumes (area x slice spacing) count every labelled slice whole, to
// half a slice on either side of its centre. Here a label's region ends where it ends in that
// convention: where a label is absent from the next slice (or the stack ends), its last slice's
// cross-section is held to the outer face of that slice (half a slice beyond its centre) and the
// region closes there flat. In distance terms, the absent slice's distance is |d| of the present
// slice, whose linear interpolation crosses zero exactly at the midpoint for every point inside.
//
// Apex closure. A short-axis stack often stops before the apex: the LV cavity is present in the
// last slice, with no myocardium beyond it, so the wall would be a tube open at both ends.
// With a cavity and a wall label given, when the cavity reaches both end slices of the labelled
// stack, the end where its cross-section is smaller is the apex (the LV narrows from base to
// apex; the other end, the base, stays open as a cut through the ventricle does). The cavity
// there ends at the slice's outer face like any label, and the wall closes it beyond the stack
// with a rounded cap: the points within the wall thickness t (3D distance) of the cavity's end
// face, inside the last slice's outer contour, t the median wall thickness of that slice (the
// distance from its outer contour to the cavity). The grid grows by the fine slices the cap
// needs; this is the one place where labels are made beyond the image, and the report says so.

#include <string>

#include <nlohmann/json.hpp>

#include "image/image3.h"

namespace proheart {

/// Slice geometry of an image: the index axis with the largest spacing and how much larger it is
/// than the finer of the two others.
struct SliceGeometry {
  int axis = 2;                  ///< index axis of the slices' normal (largest spacing)
  double slice_spacing_mm = 0;   ///< spacing along `axis`
  double in_plane_spacing_mm = 0;  ///< finer spacing of the two other axes
  double ratio = 1;              ///< slice_spacing_mm / in_plane_spacing_mm
};

/// The slice geometry of `geometry` (dims >= 1 on every axis). Ties go to the higher axis (k).
SliceGeometry slice_geometry(const ImageGeometry& geometry);

struct ShapeInterpolationParams {
  /// Spacing wanted along the slice axis (mm); 0 = the in-plane spacing. Each input slice is cut
  /// into n = max(1, round(slice spacing / this)) fine slices, so the output spacing is the
  /// input slice spacing / n (the wish rounded to a whole divisor of the slice spacing).
  /// Negative or non-finite: InputError (field "slice_spacing_mm").
  double slice_spacing_mm = 0;
  /// Label of a cavity closed at the apex by `wall_label` (see the header); 0 = no closure.
  int cavity_label = 0;
  int wall_label = 0;
  /// In-plane margin (voxels) kept around the labels' bounding box; the output is cropped to it
  /// (every voxel keeps its world position), with one empty fine slice beyond each end.
  int margin_voxels = 2;
};

/// What interpolate_slices did, for the logs and the model's metadata.
struct ShapeInterpolationReport {
  SliceGeometry input;
  int fine_slices_per_slice = 1;
  double output_slice_spacing_mm = 0;
  Vec3i output_dims = Vec3i::Zero();
  int first_slice = 0, last_slice = 0;  ///< labelled slice range of the input (along the axis)
  /// The base, when a cavity label is given and reaches an end slice (the larger end if both):
  /// that slice (-1 = none) and the plane of its outer face, where the cavity is open: a point
  /// on it and its unit normal pointing out of the stack (world mm).
  int base_slice = -1;
  Vec3 base_point_mm = Vec3::Zero();
  Vec3 base_normal = Vec3::Zero();
  /// Apex closure: which input slice was closed (-1 = none), cap thickness (mm), and the number
  /// of fine slices added beyond the image for it.
  int apex_slice = -1;
  double apex_cap_mm = 0;
  int slices_beyond_image = 0;
  /// Inner-label voxels 6-adjacent to the background inside the stack, given the outermost
  /// label (see interpolate_slices).
  std::size_t sealed_voxels = 0;
  std::string summary;  ///< one sentence for the log
  nlohmann::json to_json() const;
};

/// A label that touches the image's in-plane border has its inner distances capped there (the
/// outside of a slice counts as background), so its interpolation is least accurate on the
/// border pixels; the crop keeps `margin_voxels` around the labels when the image has them.
///
/// Shape-based interpolation of `labels` (nonzero = labelled; any number of labels) onto a grid
/// of the same in-plane voxels and `params.slice_spacing_mm` along the slice axis (the largest
/// spacing), as in the header. Then a seal: a voxel of an inner label 6-adjacent to the
/// background within the stack's extent (not beyond its end faces, where a cavity is open)
/// takes the outermost label, so the wall stays closed between slices where it was closed in
/// every slice (a thin wall whose outline moves by more than its thickness from one fine slice
/// to the next). The output is cropped to the labels' bounding box plus the margin
/// (plus the apex cap); world positions are kept. Throws InputError (field "labels") if no voxel
/// is labelled, (field "slice_spacing_mm") for a bad spacing, (field "cavity_label" /
/// "wall_label") if exactly one of the two is given.
Labels3 interpolate_slices(const Labels3& labels, const ShapeInterpolationParams& params = {},
                           ShapeInterpolationReport* report = nullptr);

/// The same for a binary mask (nonzero = inside): a mask on the fine grid.
Mask3 interpolate_slices(const Mask3& mask, const ShapeInterpolationParams& params = {},
                         ShapeInterpolationReport* report = nullptr);

}  // namespace proheart
