#pragma once
// Expert contours of short-axis cine MRI as the Sunnybrook Cardiac Data give them, placed on the
// DICOM series they were drawn on, and rasterised into label images on its grid.
//
// Files. A contour file holds one point per line, "x y": two finite numbers separated by spaces
// or tabs (blank lines and CR line ends are allowed, nothing else). Its name says what it is and
// which image it was drawn on: IM-<ssss>-<nnnn>-<k>contour-<who>.txt, where <nnnn> is the image
// number and <k> is i (endocardium: the LV blood pool) or o (epicardium); p1/p2 (papillary
// muscles) and files of other names are skipped with a warning. The contour folder is searched
// recursively (the Sunnybrook layout has i-contours/ and o-contours/ subfolders).
//
// Which image. On the Sunnybrook DICOM the image number is the InstanceNumber (0020,0013), and
// equally the number of the DICOM file name (file 47.dcm has InstanceNumber 47). It is matched to
// InstanceNumber, which survives renamed files; only when the series' InstanceNumbers are missing
// or not unique is the number of the DICOM file name used instead (the trailing digits of its
// stem: 47.dcm, IM-0001-0047.dcm). SliceLocation is never used. The image gives the contour its
// slice index (k) and phase index (frame) in the Sequence4 of read_dicom_series.
//
// Pixel frame. x is the column (index i of Image3), y the row (index j), in pixels, with the
// centre of pixel (i, j) at (x, y) = (i, j) exactly: the DICOM convention, in which
// ImagePositionPatient is the centre of the first pixel. The world point of (x, y) on slice k is
// the series' affine applied to (x, y, k): NIfTI RAS, mm, the frame of every image and mesh in
// proheart (the LPS -> RAS conversion is the DICOM reader's, not repeated here).
//
// Inside. A contour is a closed polygon (its last point joins its first). A pixel belongs to it
// when its centre is inside the polygon (even-odd rule) or on its boundary, except on the parts
// of the boundary that face smaller y (the interior lies towards larger y there: the topmost
// vertices and horizontal runs along the top). In scanline terms: an edge crosses the row y when
// y lies in (its smaller y, its larger y], and the spans between successive crossings are
// closed. The rule does not depend on the polygon's orientation. Boundary centres are common:
// the Sunnybrook points lie on a half-pixel lattice, and about 3 % of a cavity's pixels have
// their centre on the contour, so the rule decides ~1-4 % of a volume. It reproduces the label
// maps rasterised from these files beside the case (nifti/*_gt.nii.gz, made with matplotlib's
// Path.contains_points, whose boundary rule depends on orientation; it agrees with this one on the
// case's contours) voxel for voxel. Measured on its ED labels: the closed polygon differs by 236
// voxels, the open one by 1227, contours shifted by half a pixel by ~1400
// (tests/image/test_contours.cpp).

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/types.h"
#include "image/image3.h"
#include "image/image_io.h"

namespace proheart {

enum class ContourKind { endo, epi };
/// "endo" or "epi".
const char* contour_kind_name(ContourKind kind);

/// The points of a contour file's text; `file` names it in errors. InputError naming `file` and
/// the field "line N" for a line that is not two finite numbers, or the field "points" for fewer
/// than 3 points (none at all included) or a contour that encloses no area.
std::vector<Eigen::Vector2d> parse_contour_points(std::string_view text, const std::string& file);
/// parse_contour_points of a file's content (InputError field "file" if it cannot be read).
std::vector<Eigen::Vector2d> read_contour_points(const std::filesystem::path& file);

/// One expert contour on the series it was drawn on.
struct ExpertContour {
  ContourKind kind = ContourKind::endo;
  int slice = 0;                          ///< k in the series' frames
  int phase = 0;                          ///< frame index in the series
  int image_number = 0;                   ///< the <nnnn> of the file name
  std::filesystem::path file;             ///< the contour file
  std::filesystem::path image;            ///< the DICOM file it was drawn on
  std::vector<Eigen::Vector2d> pixels;    ///< (column, row), pixel centres at integers
  std::vector<Vec3> world;                ///< the same points in world (NIfTI RAS) mm
};

/// The contours of `contour_folder` on the series in `dicom_folder`, ordered by phase, slice and
/// kind (endo first). InputError (naming the contour file) for: a file that parse_contour_points
/// refuses, an image number that is not in the series (field "image number"), a point outside
/// the image (field "line N"; the image spans -0.5 .. columns - 0.5 in x), a second contour of
/// one kind on one image (field "image number"); InputError naming the folder (field "folder")
/// when it holds no contour file.
std::vector<ExpertContour> read_sunnybrook_contours(const std::filesystem::path& dicom_folder,
                                                    const std::filesystem::path& contour_folder);
/// The same on a series already read (read_dicom_series_info).
std::vector<ExpertContour> read_sunnybrook_contours(const DicomSeriesInfo& series,
                                                    const std::filesystem::path& contour_folder);

/// Coordinates rasterise_polygon accepts (pixels, in absolute value).
inline constexpr double kMaxContourCoordinate = 1e9;

/// The pixels of an nx x ny slice whose centres lie inside `polygon` (pixel frame and inside rule
/// of the file comment): nx * ny bytes 0/1, x fastest. InputError (field "points") for a point
/// that is not finite or beyond kMaxContourCoordinate.
std::vector<std::uint8_t> rasterise_polygon(const std::vector<Eigen::Vector2d>& polygon, int nx, int ny);

/// Label values of rasterise_contours.
inline constexpr int kLabelBackground = 0, kLabelCavity = 1, kLabelMyocardium = 2;

/// A label image on `grid` (the series' grid, DicomSeriesInfo::geometry) from the contours of
/// `phase`: 1 (LV cavity) inside an endocardial contour, 2 (myocardium) inside an epicardial
/// contour and not inside the endocardial contour of that slice, 0 elsewhere. InputError (field
/// "slice") if a contour's slice is outside the grid.
Labels3 rasterise_contours(const ImageGeometry& grid, const std::vector<ExpertContour>& contours, int phase);

/// The label image of one contoured phase and what it measures.
struct ContouredPhase {
  int phase = 0;                 ///< frame index in the series
  double time_ms = 0;            ///< the frame's time (mean TriggerTime, ms)
  std::vector<int> endo_slices;  ///< slices (k) with an endocardial contour, increasing
  std::vector<int> epi_slices;   ///< slices (k) with an epicardial contour, increasing
  Labels3 labels;                ///< rasterise_contours on the series' grid
  std::size_t cavity_voxels = 0, myocardium_voxels = 0;
  double cavity_ml = 0;          ///< cavity voxels x voxel volume (slice summation), mL
  double myocardium_ml = 0;      ///< myocardium voxels x voxel volume, mL
};

/// One ContouredPhase per phase that has a contour, by increasing phase.
std::vector<ContouredPhase> contoured_phases(const DicomSeriesInfo& series, const std::vector<ExpertContour>& contours);

}  // namespace proheart
